# Sensor depth noise against pseudo-label precision and OSSID's gain (issue 16). The
# factor is the depth sensor's axial noise floor (sigma_z = base + 0.0019 (z - 0.4)^2 m,
# sim/sensor.py; the streams' default is 1.2 mm, a Kinect's), from none to 5x.
# Streams: 1 scene x 50 frames each, seeds 9400.. (used for nothing else).
# The recipe is `ossid`; the figures in docs/notebook/ came from the bench recipe (commit 862743f).
# Run: ossid experiment depth_noise --out runs/exp_depth_noise
name: depth_noise
description: >-
  OSSID's pseudo-label precision and online gain against the depth sensor's axial noise.
scene: ycbv_novel
scene_overrides: [scenes=1, frames=50]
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
  levels: [[0.0, 0.006]]
