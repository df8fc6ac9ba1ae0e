# Rasteriser shift (issue 39), lighting, strength 1: dimmer, warmer (3200-4200 K) and lower
# lights than ycbv_novel (whose lights are white before their jitter, 1.5-5 at 30-85 deg).
base: ycbv_novel
name: shift_light_1
lighting:
  intensity: [0.8, 2.5]
  temperature_k: [3200, 4200]
  elevation_deg: [20, 50]
