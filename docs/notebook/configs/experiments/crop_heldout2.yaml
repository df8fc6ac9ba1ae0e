# Second held-out check of the wider pose region (adapt.crop_score 0.2, chosen on the
# development streams by scenes/experiments/crop_dev.yaml), after the first
# (scenes/experiments/crop_heldout.yaml, seeds 10000-10005: +16.5 [+6.1, +26.7] against +6.2
# at 0.5): fresh streams, seeds 10100-10105 (used for nothing else), 6 x 1 scene x 50 frames,
# the appearance recipe (scenes/adapt_appearance.yaml); no oracle (time).
# Run: ossid experiment scenes/experiments/crop_heldout2.yaml --out runs/exp_crop_heldout2 --workers 2
name: crop_heldout2
description: >-
  OSSID with the appearance recipe, the detector's boxes scoring >= 0.5 or >= 0.2 in the pose
  region, on a second set of held-out streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_appearance.yaml
adapt_overrides: [snapshot_curve=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt.adapt.crop_score
    label: score to join the crop
    levels: [0.5, 0.2]
streams: 6
seed: 10100
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
  levels: [[0.5, 0.2]]
