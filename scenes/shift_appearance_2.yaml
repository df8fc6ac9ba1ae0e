# Rasteriser shift (issue 39), object appearance, strength 2.
base: ycbv_novel
name: shift_appearance_2
appearance:
  hue_jitter: 0.2
  saturation_jitter: 0.5
  value_jitter: 0.35
