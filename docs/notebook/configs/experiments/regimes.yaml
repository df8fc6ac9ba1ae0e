# Two regimes (issue 16): the YCB-V-like streams (scenes/ycbv_novel.yaml) and the LM-O-like
# ones (scenes/lmo_like.yaml: the 8 smallest novel objects, all in every frame, in heavy
# clutter, seen from farther with LM-O's wider lens). Per regime: the crop speedup (the
# full-frame estimator's time per frame over the pretrained detector's crop pipeline, and
# over OSSID's), and OSSID's gain. The paper: 14x on LM-O, 1.9x on YCB-V.
# Streams: 1 scene x 50 frames each, seeds 9200.. (used for nothing else). Bench recipe.
# Run with one worker (the figure is a time ratio): ossid experiment
#   scenes/experiments/regimes.yaml --out runs/exp_regimes
name: regimes
description: >-
  YCB-V-like against LM-O-like streams: crop speedup (zephyr over the crop pipelines' time
  per frame), OSSID's online gain.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_bench.yaml
adapt_overrides: [snapshot_curve=false]
variants: [baseline, zephyr, ossid]
differences: [ossid-baseline]
ratios: [zephyr/baseline, zephyr/ossid]
factors:
  - key: scene
    label: regime
    levels: [scenes/ycbv_novel.yaml, scenes/lmo_like.yaml]
streams: 3
seed: 9200
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.depth.enabled=false, sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4, adapt.warmup_targets=0]
