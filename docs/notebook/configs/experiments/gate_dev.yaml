# Development probe of the round gate (issue 14; ossid.online.gate, adapt.gate_labels) on the
# streams of the demo's second design probe (seeds 5800-5802, 3 x 40 frames of 5-8 novel
# objects, used for nothing else): one of them lost 12 mAP with OSSID from all-precise labels
# (docs/benchmarks.md, "Demo design, session 27"). The demo's round schedule (a round every
# 16 labels of 64 samples), the wide-crop recipe; held back per round: 0 (no gate) or 4.
# Run: ossid experiment scenes/experiments/gate_dev.yaml --out runs/exp_gate_dev --workers 2
name: gate_dev
description: >-
  The round gate on development streams: OSSID (wide-crop recipe, a round every 16 labels)
  with 0 or 4 of each round's newest labels held back to judge it.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=40]
adapt_overrides:
  [snapshot_curve=false, adapt.oracle_pose=false, adapt.finetune_every=16, adapt.round_samples=64]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_wide_crop.yaml]
  - key: adapt.adapt.gate_labels
    label: held back
    levels: [0, 4]
streams: 3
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
