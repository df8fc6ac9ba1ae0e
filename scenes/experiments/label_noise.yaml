# How precise must pseudo-labels be for online learning to help? The oracle (the online loop
# trained on ground-truth labels) with a set fraction of its labels made wrong: moved onto
# another object of the same frame (ossid.online.label_noise, `other_object`), the failure
# of a pose fitted onto the wrong object. Gain = oracle - pretrained baseline, online mAP.
# Detection only (adapt.oracle.pose=false): the question is the detector's learning.
# Streams: 1 scene x 50 frames of the 21 novel objects each, seeds 9100.. (used for
# nothing else; nothing was tuned on them).
# The recipe is `ossid`; the figures in docs/notebook/ came from the bench recipe (commit 862743f).
# Run: ossid experiment label_noise --out runs/exp_label_noise
# Tiny version (the test suite's): ... --tiny
name: label_noise
description: >-
  Online detection gain of the oracle against the share of its labels moved onto another
  object (pseudo-label precision).
scene: ycbv_novel
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [adapt.oracle.pose=false, adapt.oracle.noise=other_object, snapshot_curve=false]
variants: [baseline, oracle]
differences: [oracle-baseline]
factors:
  - key: adapt.adapt.oracle.label_noise
    label: share of wrong labels
    levels: [0.0, 0.1, 0.2, 0.4]
streams: 4
seed: 9100
tiny:
  levels: [[0.0, 0.5]]
