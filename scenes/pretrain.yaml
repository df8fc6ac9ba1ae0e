# Pretraining data for the detector and the pose scorer: only `pretrain` objects (disjoint
# from the 21 novel YCB-Video objects). BlenderProc-like random views of each pile.
name: pretrain
scenes: 200
frames: 10
seed: 1000
objects:
  split: pretrain
  count: [5, 10]
  face_budget: 3000
distractors:
  split: null
  count: 0
appearance:
  hue_jitter: 0.0
  saturation_jitter: 0.0
  value_jitter: 0.0
table:
  size_m: [1.0, 0.8]
  textures: [wood, checker, tiles, fabric]
  kind: slab
background:
  kind: room
  textures: [plain, tiles]
physics:
  drop_height_m: [0.05, 0.35]
  drop_radius_m: 0.15
camera:
  preset: lmo
  mode: random_views
  radius_m: [0.5, 1.0]
  elevation_deg: [20, 85]
  lookat_jitter_m: 0.05
lighting:
  count: [1, 3]
  intensity: [2.0, 6.0]
  color_jitter: 0.1
  ambient: [0.2, 0.5]
sensor:
  depth: {enabled: false}
  rgb: {enabled: false}
output:
  split: train_pbr
  depth_scale: 0.1
