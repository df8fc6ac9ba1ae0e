# Development sweep of the appearance check in OSSID's acceptance (issue 14, session 24), on
# the development streams of scenes/experiments/acceptance.yaml (seeds 5600..; tuning only,
# never reported as results). The base is the coverage recipe (scenes/adapt_coverage.yaml:
# joint rule, confidence > 0.1, score > -25, no warm-up), whose labels were 78% precise here
# and 63% on fresh streams. On two of these streams the colour agreement of its labels
# separated right from wrong ones with ROC area 0.97 (confidence 0.66, score 0.76):
# `python bench/appearance_labels.py RUN/ossid-*/records.json DATA ...`. Factors: the
# appearance bar, and the full-frame warm-up (targets posed on the whole frame first).
# Run: ossid experiment scenes/experiments/appearance_dev.yaml --out runs/exp_appearance_dev
name: appearance_dev
description: >-
  OSSID's labels, their precision and its online gain against the appearance bar (colour
  agreement of the pose) and the full-frame warm-up, coverage bars, development streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_coverage.yaml
adapt_overrides: [snapshot_curve=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt.adapt.appearance_threshold
    label: appearance bar (colour agreement)
    levels: [0.4, 0.5, 0.6]
  - key: adapt.adapt.warmup_targets
    label: full-frame warm-up (targets)
    levels: [0, 128]
streams: 3
seed: 5600
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
  levels: [[0.4, 0.5], [0, 2]]
