# The paper's Table II question under online learning (issue 16): the detector matching 10
# or 160 of its templates (of 42 views x 6 in-plane rotations), for the pretrained detector,
# OSSID and the oracle (detection only). The paper (LM-O): DTOID 10 -> 160 templates
# raises mAP and costs 50 -> 430 ms; both gain from online learning.
# Streams: 1 scene x 50 frames each, seeds 9500.. (used for nothing else).
# The recipe is `ossid`; the figures in docs/notebook/ came from the bench recipe (commit 862743f).
# Run: ossid experiment templates --out runs/exp_templates
name: templates
description: >-
  10 against 160 detector templates: pretrained, OSSID and the oracle, online mAP and time.
scene: ycbv_novel
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle.pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline]
factors:
  - key: adapt.adapt.n_templates
    label: detector templates
    levels: [10, 160]
streams: 3
seed: 9500
tiny:
  levels: [[4, 8]]
