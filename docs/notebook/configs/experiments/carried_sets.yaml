# Carried labels (scenes/adapt_carried.yaml: the support recipe with labels carried between
# frames) against the pretrained detector and the oracle on the streams of the held-out sets
# 11 and 10 (the held-out design: 6 x 1 scene x 50 frames of 5-8 novel objects, a round per
# 32 labels of 128 samples), where the support recipe ran side by side, for a paired check.
# The settings were chosen on development streams only (seeds 5800-5802) before either set
# was run with them. Run it into the set's folder, with its seed, so that the pretrained
# detector's and the oracle's runs are reused (neither reads the acceptance settings):
#   set 11: ossid experiment scenes/experiments/carried_sets.yaml --out runs/exp_set11 --workers 2 seed=12900
#   set 10: ... --out runs/exp_support_heldout seed=12800
name: carried_sets
description: >-
  OSSID with carried labels against the pretrained detector and the oracle on a held-out
  set's streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_carried.yaml]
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
