# A ninth held-out set for the colour bar 0.5 (scenes/adapt_colour_bar.yaml), next to the
# pretrained detector and the oracle (detection only: the gap share), on the held-out sets'
# stream design: fresh streams, seeds 12700-12705 (used for nothing else), 6 x 1 scene x 50
# frames of 5-8 novel objects; a round per 32 labels of 128 samples. The bar was chosen
# before this set was drawn; the set firms up the pooled gap share of sets 4, 5, 7 and 8.
# Run: ossid experiment scenes/experiments/colour_bar_set9.yaml --out runs/exp_colour_bar_set9 --workers 2
name: colour_bar_set9
description: >-
  OSSID with the colour bar 0.5 against the pretrained detector and the oracle, on a fresh
  held-out set.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_colour_bar.yaml]
streams: 6
seed: 12700
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
