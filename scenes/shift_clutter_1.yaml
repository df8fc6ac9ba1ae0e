# Rasteriser shift (issue 39), textures, strength 1: 16 printed-sheet patches over the table
# (table.clutter 0.4), which no pretraining scene has.
base: ycbv_novel
name: shift_clutter_1
table:
  clutter: 0.4
