# Development probe (issue 14, session 32): the support-plane test (scenes/adapt_support.yaml,
# the colour-bar recipe with adapt.support_threshold 0.2) against the colour-bar recipe, in
# the loop, on the colour bar's development streams (seeds 5800-5802, 3 x 40 frames of 5-8
# objects; scenes/experiments/coverage_dev.yaml). Development streams only; the held-out
# check is scenes/experiments/support_heldout.yaml.
# Run: ossid experiment scenes/experiments/support_dev.yaml --out runs/dev_cov --workers 2
name: support_dev
description: >-
  OSSID with and without the support-plane test against the pretrained detector and the
  oracle, on development streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=40]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_colour_bar.yaml, scenes/adapt_support.yaml]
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
