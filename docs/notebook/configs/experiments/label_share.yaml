# How much of its own gain the oracle keeps when it labels only a share of the targets
# (issue 14, session 33): the oracle (ground-truth labels, same loop, detection only) with
# the support recipe's schedule (scenes/adapt_support.yaml: a round per 32 labels of 128
# samples, lr 1e-3) labelling a seeded share of the targets, on the streams of the held-out
# set 11 (scenes/experiments/set11_heldout.yaml, seeds 12900-12905; an analysis of the
# learner, nothing tuned on it). OSSID labels about 60-65% of the targets the oracle labels;
# this says what that share of correct labels, drawn at random, is worth.
# Run: ossid experiment scenes/experiments/label_share.yaml --out runs/exp_set11 --workers 2
# (the same folder: its datasets, baseline runs and full oracle runs are reused)
name: label_share
description: >-
  The oracle's online gain against the share of targets it labels (correct labels only),
  with the support recipe's schedule, on held-out streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_support.yaml
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, oracle]
differences: [oracle-baseline]
factors:
  - key: adapt.adapt.oracle_fraction
    label: share of targets the oracle labels
    levels: [0.5, 0.65, 0.8, 1.0]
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
  levels: [[0.5, 1.0]]
