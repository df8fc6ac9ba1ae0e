# The support-plane test (scenes/adapt_support.yaml) against the pretrained detector on the
# streams of the earlier held-out sets (the held-out sets' stream design: 6 x 1 scene x 50
# frames of 5-8 novel objects, a round per 32 labels of 128 samples), for the gap share
# pooled over sets run with it. The test's bars were chosen on development streams only
# (scenes/experiments/support_dev.yaml); these sets were run with the colour bar before, and
# their recorded labels replayed (bench/support_replay.py) after the bars were chosen. Run it
# into a set's colour-bar folder, with its seed, so that the pretrained detector's runs are
# reused; the oracle is that set's (it reads no acceptance bar):
#   set 9: ossid experiment scenes/experiments/support_sets.yaml --out runs/exp_colour_bar_set9 --workers 2 seed=12700
#   set 7: ... --out runs/exp_colour_bar_set7 seed=12400; set 4: runs/exp_colour_bar_set4
#   seed=10000; set 5: runs/exp_colour_bar_set5 seed=10100
name: support_sets
description: >-
  OSSID with the support-plane test against the pretrained detector on an earlier held-out
  set's streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_support.yaml]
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
