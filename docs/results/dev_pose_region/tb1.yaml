base: ossid
name: tb1
adapt:
  crop:
    trained_boxes: 1
