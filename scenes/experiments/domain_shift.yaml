# The paper's domain gap, controlled (issue 39): the same streams (same seeds: the same
# layouts, poses and camera paths) rendered by the rasteriser the detector and the scorer were
# pretrained on (pyrender) and by a path tracer (Cycles through BlenderProc, the photoreal
# extra: `make photoreal`). Per rendering: the pretrained detector (baseline), OSSID and the
# oracle; across it, `ossid analyze shift RUN/results.json` gives the pretrained detector's
# drop, OSSID's gain in each rendering and the share of the drop it recovers.
# Cycles at 4 samples with the Intel denoiser (docs/performance.md: the quality/time trade-off,
# bench/cycles_quality.py), one thread per worker; each stream is rendered once (its dataset
# folder is keyed by its resolved config, generation resumes frame by frame).
# Run: ossid experiment domain_shift --out runs/domain_shift --workers 2
name: domain_shift
description: >-
  Pretrained on the rasteriser, tested on the rasteriser and on Cycles renderings of the same
  streams: the pretrained detector's drop, OSSID's gain in each rendering, the share it recovers.
scene: ycbv_novel
scene_overrides: [scenes=1, frames=30, render.samples=4, render.denoiser=intel]
adapt_overrides: [snapshot_curve=false, adapt.oracle.pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: scene.render.backend
    label: renderer
    levels: [pyrender, blenderproc]
streams: 3
seed: 13700
tiny:
  levels: [[pyrender]]
