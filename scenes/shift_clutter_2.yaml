# Rasteriser shift (issue 39), textures, strength 2: 40 patches over the table and over the
# floor and every wall.
base: ycbv_novel
name: shift_clutter_2
table:
  clutter: 1.0
background:
  clutter: 1.0
