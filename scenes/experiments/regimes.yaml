# Two regimes (issue 16): the YCB-V-like streams (ycbv_novel) and the LM-O-like
# ones (lmo_like: the 8 smallest novel objects, all in every frame, in heavy
# clutter, seen from farther with LM-O's wider lens). Per regime: the crop speedup (the
# full-frame estimator's time per frame over the pretrained detector's crop pipeline, and
# over OSSID's), and OSSID's gain. The paper: 14x on LM-O, 1.9x on YCB-V.
# Streams: 1 scene x 50 frames each, seeds 9200.. (used for nothing else).
# The recipe is `ossid`; the figures in docs/notebook/ came from the bench recipe (commit 862743f).
# Run with one worker (the figure is a time ratio): ossid experiment
#   regimes --out runs/exp_regimes
name: regimes
description: >-
  YCB-V-like against LM-O-like streams: crop speedup (zephyr over the crop pipelines' time
  per frame), OSSID's online gain.
scene: ycbv_novel
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false]
variants: [baseline, zephyr, ossid]
differences: [ossid-baseline]
ratios: [zephyr/baseline, zephyr/ossid]
factors:
  - key: scene
    label: regime
    levels: [ycbv_novel, lmo_like]
streams: 3
seed: 9200
