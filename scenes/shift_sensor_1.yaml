# Rasteriser shift (issue 39), RGB sensor, strength 1: against ycbv_novel's (noise 2 levels,
# blur up to 0.8 px, gain 0.85-1.15), noisier, blurrier, a wider exposure.
base: ycbv_novel
name: shift_sensor_1
sensor:
  rgb:
    enabled: true
    gaussian_sigma: 5.0
    blur_sigma_px: [0.8, 1.5]
    exposure_gain: [0.7, 1.3]
