# Training noise on development streams (issue 14): the demo's design streams (seeds
# 5800-5803, 4 x 45 frames of 2-4 novel objects; scenes/experiments/demo_dev.yaml) with the
# finetune's own seed varied (adapt.seed: the order of each round's samples, the draw of older
# labels, the photometric augmentation). The streams and the pose searches are the same; how
# far OSSID's mAP moves from the training draw alone says what difference between two recipes
# a few streams can resolve. Seed 0 is the demo's (it reproduces demo_dev's OSSID runs).
# Run: ossid experiment scenes/experiments/seed_noise_dev.yaml --out runs/exp_seed_noise_dev --workers 2
name: seed_noise_dev
description: >-
  OSSID (wide-crop recipe, the demo's schedule) on the demo's development streams under three
  finetune seeds: the training draw's share of a stream's figure.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=45, "objects.count=[2, 4]"]
adapt_overrides:
  [snapshot_curve=false, adapt.oracle_pose=false, adapt.finetune_every=16, adapt.round_samples=64]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_wide_crop.yaml]
  - key: adapt.adapt.seed
    label: finetune seed
    levels: [0, 1, 2]
streams: 4
seed: 5800
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
  levels: [[scenes/adapt_wide_crop.yaml], [0, 1]]
