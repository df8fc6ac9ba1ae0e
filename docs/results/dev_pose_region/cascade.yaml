base: ossid
name: cascade
adapt:
  crop:
    cascade: true
