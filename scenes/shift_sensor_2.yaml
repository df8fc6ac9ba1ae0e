# Rasteriser shift (issue 39), RGB sensor, strength 2.
base: ycbv_novel
name: shift_sensor_2
sensor:
  rgb:
    enabled: true
    gaussian_sigma: 10.0
    blur_sigma_px: [1.5, 2.5]
    exposure_gain: [0.55, 1.45]
