base: ossid
name: tb1_s64
adapt:
  crop:
    trained_boxes: 1
  rounds:
    samples: 64
