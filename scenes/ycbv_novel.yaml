# Held-out test streams of the 21 novel YCB-Video objects, in an environment that differs
# from pretraining: other table and wall textures, warmer and dimmer lights, per-scene
# appearance jitter, pretrain objects as distractors, sensor noise, YCB-V camera, smooth
# camera trajectories (like YCB-Video clips).
name: ycbv_novel
scenes: 6
frames: 50
seed: 2000
objects:
  split: ycbv
  count: [5, 8]
  face_budget: 3000
distractors:
  split: pretrain
  count: [0, 2]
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
  drop_radius_m: 0.12
camera:
  preset: ycbv
  mode: trajectory
  radius_m: [0.6, 1.0]
  elevation_deg: [30, 70]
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
