# How many correct labels the online detector needs (issue 14, session 24): the oracle
# (ground-truth labels, same loop, detection only) labelling a seeded share of the targets,
# on the streams of conflict_heldout (seeds 9800-9805; an analysis of the learner, nothing
# tuned on it). The recipe is `ossid`; the figures in docs/notebook/ came from the appearance
# recipe (commit 862743f), whose OSSID labelled ~29% of these streams' targets.
# Run: ossid experiment label_count --out runs/exp_label_count
name: label_count
description: >-
  The oracle's online gain against the share of targets it labels (correct labels only),
  with the OSSID recipe's schedule.
scene: ycbv_novel
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle.pose=false]
variants: [baseline, oracle]
differences: [oracle-baseline]
factors:
  - key: adapt.adapt.oracle.fraction
    label: share of targets the oracle labels
    levels: [0.1, 0.3]
streams: 6
seed: 9800
tiny:
  levels: [[0.5, 1.0]]
