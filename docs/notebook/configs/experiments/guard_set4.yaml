# The object guard (scenes/adapt_object_guard.yaml) on held-out set 4's streams (seeds
# 10000-10005, scenes/experiments/crop_heldout.yaml: the same scene overrides, so the
# same datasets), for the gap share pooled over sets 4, 5 and 7. The guard was chosen on
# development streams only and never run on these before. The wide-crop recipe's runs and the
# oracle on these streams are in docs/experiments/crop_heldout/ .
# Run: ossid experiment scenes/experiments/guard_set4.yaml --out runs/exp_guard_set4 --workers 2
name: guard_set4
description: >-
  OSSID with the object guard against the pretrained detector on held-out set 4's streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_object_guard.yaml]
streams: 6
seed: 10000
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
