# Rasteriser shift (issue 39), lighting, strength 2: dim, candle-warm (2000-2700 K), grazing.
base: ycbv_novel
name: shift_light_2
lighting:
  intensity: [0.4, 1.2]
  temperature_k: [2000, 2700]
  elevation_deg: [10, 30]
