# How precise must pseudo-labels be for online learning to help? The oracle (the online loop
# trained on ground-truth labels) with a set fraction of its labels made wrong: moved onto
# another object of the same frame (ossid.online.label_noise, `other_object`), the failure
# of a pose fitted onto the wrong object. Gain = oracle - pretrained baseline, online mAP.
# Detection only (adapt.oracle_pose=false): the question is the detector's learning.
# Streams: 1 scene x 50 frames of the 21 novel objects each, seeds 9100.. (used for
# nothing else; nothing was tuned on them). The recipe is the bench's (scenes/adapt_bench.yaml).
# Run: ossid experiment scenes/experiments/label_noise.yaml --out runs/exp_label_noise
# Tiny version (the test suite's): ... --tiny
name: label_noise
description: >-
  Online detection gain of the oracle against the share of its labels moved onto another
  object (pseudo-label precision), on the bench recipe.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_bench.yaml
adapt_overrides: [adapt.oracle_pose=false, adapt.oracle_noise=other_object, snapshot_curve=false]
variants: [baseline, oracle]
differences: [oracle-baseline]
factors:
  - key: adapt.adapt.oracle_label_noise
    label: share of wrong labels
    levels: [0.0, 0.1, 0.2, 0.4]
streams: 4
seed: 9100
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.depth.enabled=false, sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4, adapt.warmup_targets=0]
  levels: [[0.0, 0.5]]
