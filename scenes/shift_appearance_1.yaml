# Rasteriser shift (issue 39), object appearance, strength 1: the test objects' colours
# jittered per scene against their templates (ycbv_novel: hue 0.03, saturation and value 0.15).
base: ycbv_novel
name: shift_appearance_1
appearance:
  hue_jitter: 0.08
  saturation_jitter: 0.3
  value_jitter: 0.25
