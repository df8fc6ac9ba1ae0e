# How many correct labels the online detector needs (issue 14, session 24): the oracle
# (ground-truth labels, same loop, detection only) labelling a seeded share of the targets,
# on the streams of scenes/experiments/conflict_heldout.yaml (seeds 9800-9805; an
# analysis of the learner, nothing tuned on it). The appearance recipe's OSSID labelled
# ~29% of these streams' targets (84 of ~295 per stream) at 85% precision and gained -0.6.
# Run: ossid experiment scenes/experiments/label_count.yaml --out runs/exp_conflict_heldout
# (the same folder: its datasets and baseline runs are reused)
name: label_count
description: >-
  The oracle's online gain against the share of targets it labels (correct labels only),
  with the appearance recipe's schedule, on held-out streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_appearance.yaml
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, oracle]
differences: [oracle-baseline]
factors:
  - key: adapt.adapt.oracle_fraction
    label: share of targets the oracle labels
    levels: [0.1, 0.3]
streams: 6
seed: 9800
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
  levels: [[0.5, 1.0]]
