# Coverage against precision: OSSID's pseudo-label acceptance bar (the joint rule's
# confidence bar, adapt.threshold; the score bar stays the scorer's calibrated one) against
# the labels it yields, their precision and the online gain over the pretrained detector.
# Stop 22 found that the oracle gains +28 mAP even from 64%-precise labels when every
# target is labelled, while OSSID's 91.5%-precise labels cover 15% of the bench's targets:
# is a lower bar (more labels, less precise) the lever?
# DEVELOPMENT streams: seeds 5600.. (1 scene x 50 frames each, used for tuning only; the
# figures chosen here are reported on fresh seeds, never these). The recipe is the bench's
# (scenes/adapt_bench.yaml): bar 0.5 is the bench's, 0.6 about the scorer's calibrated 0.606.
# Run: ossid experiment scenes/experiments/acceptance.yaml --out runs/exp_acceptance
name: acceptance
description: >-
  OSSID's labels, their precision and its online gain against the pose-acceptance bar
  (joint rule, confidence), development streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_bench.yaml
adapt_overrides: [snapshot_curve=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt.adapt.threshold
    label: confidence bar (joint rule)
    levels: [0.6, 0.5, 0.4, 0.3, 0.2, 0.1, 0.0]
streams: 3
seed: 5600
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4, adapt.warmup_targets=0]
  levels: [[0.5, 0.2]]
