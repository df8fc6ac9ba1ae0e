# Development sweep of OSSID's pose region with the appearance recipe (issue 14, session 25),
# on the development streams of scenes/experiments/appearance_dev.yaml (seeds 5600..; tuning
# only, never reported as results). The colour agreement now guards label precision (98.8%
# there), and label count limits the gain (docs/benchmarks.md, "How many correct labels the
# learner needs"): a crop holding more of the detector's boxes (a lower score to join it) or
# larger boxes gives the pose search more chances to find the target when the top box is
# wrong, at the price of more wrong objects to fit, which the colour bar should reject.
# Run: ossid experiment scenes/experiments/crop_dev.yaml --out runs/exp_crop_dev --workers 2
name: crop_dev
description: >-
  OSSID's labels, their precision and its online gain against the pose region (the score a
  box needs to join the crop, and the boxes' enlargement), appearance recipe, development
  streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_appearance.yaml
adapt_overrides: [snapshot_curve=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt.adapt.crop_score
    label: score to join the crop
    levels: [0.5, 0.2, 0.05]
  - key: adapt.adapt.crop_enlarge
    label: box enlargement
    levels: [1.2, 1.6]
streams: 3
seed: 5600
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
  levels: [[0.5, 0.05], [1.2, 1.6]]
