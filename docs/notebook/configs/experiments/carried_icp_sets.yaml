# Carried labels with the overlap test and carried poses refined by ICP
# (scenes/adapt_carried_icp.yaml) against the pretrained detector, on the streams of the
# held-out sets the overlap recipe ran on (scenes/experiments/carried_overlap_sets.yaml), for
# a paired check, and on fresh set 13 with the oracle side by side. The setting was chosen on
# development streams only (seeds 5800-5802) before any held-out set ran with it. Run it into
# the set's folder, with its seed, so that the pretrained detector's runs are reused:
#   ossid experiment scenes/experiments/carried_icp_sets.yaml --out runs/exp_colour_bar_set4 --workers 2 seed=10000
# (sets 5, 7, 9: --out runs/exp_colour_bar_setN, seeds 10100, 12400, 12700; set 10: --out
# runs/exp_support_heldout seed=12800; set 11: --out runs/exp_set11 seed=12900; set 12: --out
# runs/exp_set12 seed=13000); fresh set 13: --out runs/exp_set13 seed=13100
# "variants=[baseline, ossid, oracle]" "differences=[ossid-baseline, oracle-baseline, ossid-oracle]".
name: carried_icp_sets
description: >-
  OSSID with carried labels, the overlap test and carried poses refined by ICP against the
  pretrained detector on a held-out set's streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_carried_icp.yaml]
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
