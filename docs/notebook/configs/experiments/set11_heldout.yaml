# A second fresh held-out set for the two recipes of sessions 31-32 (issue 14, session 33):
# the support recipe (scenes/adapt_support.yaml) and the colour-bar recipe it extends
# (scenes/adapt_colour_bar.yaml), side by side, each next to the pretrained detector and the
# oracle (detection only: the gap share), on a fresh held-out set 11: seeds 12900-12905 (used
# for nothing else), 6 x 1 scene x 50 frames of 5-8 novel objects; a round per 32 labels of
# 128 samples. Nothing was changed in either recipe after set 10; this set was drawn to
# settle the borderline gap share of session 32 on clean streams, and is the last set run
# for that (its figures are reported whatever they are).
# Run: ossid experiment scenes/experiments/set11_heldout.yaml --out runs/exp_set11 --workers 2
name: set11_heldout
description: >-
  OSSID with the support-plane test and with the colour bar alone, each next to the
  pretrained detector and the oracle, on a second fresh held-out set.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_colour_bar.yaml, scenes/adapt_support.yaml]
streams: 6
seed: 12900
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
