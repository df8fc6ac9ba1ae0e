# Development probes for the demo's stream (issue 14, item 7; seeds 5800.., used for nothing
# else): independent single-scene streams like the held-out sets, short enough for four
# variants to fit the demo's 15 minutes on 2 cores; the wide-crop recipe
# (scenes/adapt_wide_crop.yaml), the oracle detection-only. The file holds the design the
# probes chose (docs/benchmarks.md, "Demo design, session 27"): 4 streams x 45 frames of 2-4
# novel objects, a round every 16 labels of 64 samples (the recipe's 4 samples per new label;
# its 32 labels per round gave a stream 1-2 rounds). The earlier probes, as overrides:
#   "scene_overrides=[scenes=1, frames=30, \"objects.count=[4, 6]\"]" "adapt_overrides=[snapshot_curve=false, adapt.oracle_pose=false]"
#   "scene_overrides=[scenes=1, frames=40]" streams=3 "adapt_overrides=[snapshot_curve=false, adapt.oracle_pose=false]"
# Run: ossid experiment scenes/experiments/demo_dev.yaml --out runs/exp_demo_dev3 --workers 2
name: demo_dev
description: >-
  The demo's design on development streams: OSSID (wide-crop recipe) against the pretrained
  detector, the oracle and the full-frame estimator, on short single-scene streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=45, "objects.count=[2, 4]"]
adapt_overrides:
  [snapshot_curve=false, adapt.oracle_pose=false, adapt.finetune_every=16, adapt.round_samples=64]
variants: [baseline, zephyr, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle, ossid-zephyr]
ratios: [zephyr/baseline, ossid/baseline]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_wide_crop.yaml]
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
