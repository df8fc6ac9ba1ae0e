# Second development sweep after scenes/experiments/acceptance.yaml, on the same development
# streams (seeds 5600..; tuning only, never reported as results): with the joint rule's
# confidence bar at 0.1 (where the score bar alone decided: 0.1 and 0.0 gave the same
# labels), the score bar (the scorer's calibrated -16.72, lower) against the length of the
# full-frame warm-up (targets posed on the whole frame before the detector's crop is trusted;
# the authors' YCB-V run uses 128).
# Run: ossid experiment scenes/experiments/acceptance_score.yaml --out runs/exp_acceptance_score
name: acceptance_score
description: >-
  OSSID's labels, their precision and its online gain against the pose-score bar and the
  full-frame warm-up, confidence bar 0.1, development streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_bench.yaml
adapt_overrides: [snapshot_curve=false, adapt.threshold=0.1]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt.adapt.score_threshold
    label: score bar (joint rule)
    levels: [-16.72, -25.0]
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
  levels: [[-16.72, -25.0], [0, 2]]
