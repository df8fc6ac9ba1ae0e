# The domain gap, made (issue 39). Cycles alone makes none for the shipped detector
# (experiment domain_shift: -1.1 [-5.1, +1.7] mAP on 3 streams); of the rasteriser's shifts
# at their milder strength, only the table clutter made a drop whose interval is above 0
# (experiment shift_strength: +21.8 [+10.7, +40.1]). The test domain here is that clutter
# rendered by Cycles; on the same streams (same seeds: the same layouts, poses and camera
# paths), the pretraining-like rendering (ycbv_novel on the rasteriser) is the source and the
# clutter on the rasteriser separates the two causes. 50 frames a stream, as the held-out sets.
# `ossid analyze shift RUN/results.json --target 2` gives the drop to Cycles with clutter and
# the share of it OSSID recovers; `--target 1` the clutter alone.
# Run: ossid experiment domain_gap --out runs/domain_gap --workers 2
name: domain_gap
description: >-
  Pretrained on the rasteriser, tested on the same streams rendered by the rasteriser, with
  unseen table clutter, and with that clutter by Cycles: the drop and OSSID's recovery.
scene: ycbv_novel
scene_overrides: [scenes=1, frames=50, render.samples=4, render.denoiser=intel]
adapt_overrides: [snapshot_curve=false, adapt.oracle.pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: scene
    label: domain
    levels: [ycbv_novel, shift_clutter_1, shift_clutter_1_cycles]
streams: 3
seed: 13900
tiny:
  levels: [[ycbv_novel, shift_clutter_1]]
