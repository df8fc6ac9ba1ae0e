# The colour bar 0.5 (scenes/adapt_colour_bar.yaml) on held-out set 4's streams (seeds
# 10000-10005, scenes/experiments/crop_heldout.yaml: the same scene overrides, so the
# same datasets), for the gap share pooled over the held-out sets. The bar was chosen on
# development streams only; set 4 was run with the object guard before (guard_set4.yaml) and
# never with this bar. Its oracle is that of set 4's wide-crop runs (the oracle reads no bar).
# Run: ossid experiment scenes/experiments/colour_bar_set4.yaml --out runs/exp_colour_bar_set4 --workers 2
name: colour_bar_set4
description: >-
  OSSID with the colour bar 0.5 against the pretrained detector on held-out set 4's streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_colour_bar.yaml]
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
