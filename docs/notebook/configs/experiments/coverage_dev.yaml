# Development probe (issue 14, session 31): the object-guard recipe's appearance bar
# (adapt.appearance_threshold: the pose's colour agreement must exceed it). On the guard's
# development streams (seeds 5800-5802, 3 x 40 frames of 5-8 objects), the recorded run's
# crop poses were right for 68% of the targets, but 22% of the targets had a right pose that
# the loop rejected, 120 of 139 of them by the appearance bar 0.6 (bench/coverage_funnel.py).
# Development streams only; the held-out check is scenes/experiments/coverage_heldout.yaml.
# Run: ossid experiment scenes/experiments/coverage_dev.yaml --out runs/dev_cov --workers 2
name: coverage_dev
description: >-
  OSSID (object-guard recipe) against the pretrained detector at three appearance bars, on
  development streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=40]
adapt: scenes/adapt_object_guard.yaml
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt.adapt.appearance_threshold
    label: appearance bar (colour agreement)
    levels: [0.4, 0.5, 0.6]
streams: 3
seed: 5800
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
  levels: [[0.4, 0.6]]
