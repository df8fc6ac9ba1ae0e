# Sensor depth noise against pseudo-label precision and OSSID's gain (issue 16). The
# factor is the depth sensor's axial noise floor (sigma_z = base + 0.0019 (z - 0.4)^2 m,
# sim/sensor.py; the streams' default is 1.2 mm, a Kinect's), from none to 5x.
# Streams: 1 scene x 50 frames each, seeds 9400.. (used for nothing else). Bench recipe.
# Run: ossid experiment scenes/experiments/depth_noise.yaml --out runs/exp_depth_noise
name: depth_noise
description: >-
  OSSID's pseudo-label precision and online gain against the depth sensor's axial noise.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_bench.yaml
adapt_overrides: [snapshot_curve=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: scene.sensor.depth.axial_sigma_base_m
    label: depth noise floor (m)
    levels: [0.0, 0.0012, 0.003, 0.006]
streams: 3
seed: 9400
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4, adapt.warmup_targets=0]
  levels: [[0.0, 0.006]]
