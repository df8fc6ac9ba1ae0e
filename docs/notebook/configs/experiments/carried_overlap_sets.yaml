# Carried labels with the overlap test (scenes/adapt_carried_overlap.yaml: a carried label
# that claims a tenth of a frame label's pixels is dropped) against the pretrained detector
# on the streams of a held-out set that ran the carried recipe (scenes/experiments/
# carried_sets.yaml), for a paired check; the oracle is the earlier run's on the same streams
# (bench/gap_share.py --oracle). The setting was chosen on development streams only (seeds
# 5800-5802) before any held-out set ran with it. Run it into the set's folder, with its seed,
# so that the pretrained detector's runs are reused:
#   ossid experiment scenes/experiments/carried_overlap_sets.yaml --out runs/exp_colour_bar_set4 --workers 2 seed=10000
# (sets 5, 7, 9, 10, 11: seeds 10100, 12400, 12700, 12800, 12900).
name: carried_overlap_sets
description: >-
  OSSID with carried labels and the overlap test against the pretrained detector on a
  held-out set's streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_carried_overlap.yaml]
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
