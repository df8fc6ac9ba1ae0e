# The LM-O-like regime (issue 16): smaller objects in heavier clutter, seen from farther
# with a wider lens. Like LineMOD-Occlusion: every frame shows all 8 targets (LM-O annotates
# its 8 objects in each of its 1214 frames), 8-14 cm objects (LM-O's are 10-26 cm), heavy
# occlusion by untargeted clutter (here 6-10 pretrain objects dropped among the targets),
# the LM-O camera (fx 572 at 640x480, against YCB-V's 1066) from 0.7-1.0 m: visible boxes a
# fraction of YCB-V's. The environment (table, room, lights, sensor noise) is ycbv_novel's.
# Measured (docs/notebook/bench/regime_stats.py): see docs/notebook/benchmarks.md, "Regimes".
name: lmo_like
scenes: 6
frames: 50
seed: 2000
objects:
  split: lmo_like
  count: [8, 8]
  face_budget: 3000
distractors:
  split: pretrain
  count: [6, 10]
appearance:
  hue_jitter: 0.03
  saturation_jitter: 0.15
  value_jitter: 0.15
table:
  size_m: [1.2, 0.8]
  textures: [marble, noise, plain]
  kind: slab
background:
  kind: room
  textures: [noise, marble]
physics:
  drop_height_m: [0.05, 0.3]
  drop_radius_m: 0.15
camera:
  preset: lmo
  mode: trajectory
  radius_m: [0.7, 1.0]
  elevation_deg: [25, 65]
  arc_deg: [60, 150]
  lookat_jitter_m: 0.03
lighting:
  count: [1, 2]
  intensity: [1.5, 5.0]
  color_jitter: 0.3
  ambient: [0.1, 0.35]
sensor:
  depth:
    enabled: true
  rgb:
    enabled: true
output:
  split: test
  depth_scale: 0.1
