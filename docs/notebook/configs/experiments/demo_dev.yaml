# Development probes for the demo's stream (issue 14, item 7; seeds 5800.., 5900.., 6100..,
# used for nothing else): independent single-scene streams like the held-out sets, short
# enough for four variants to fit the demo's 15 minutes on 2 cores; the oracle
# detection-only. The file holds the design the probes chose last (docs/benchmarks.md, "The
# object guard"; session 30): 5 streams x 32 frames of 3-5 novel objects, the object-guard
# recipe (scenes/adapt_object_guard.yaml) with a round every 16 labels of 64 samples. On
# seeds 6100-6104 (this file) OSSID gained +10.8 [+2.8, +18.9] with the guard and +8.4
# [-1.2, +18.2] without; on 5900-5903 (4 streams) +19.3 [+5.8, +32.1] and +17.8. The session
# 27 design, 4 x 45 frames of 2-4 objects with the wide-crop recipe (scenes/adapt_wide_crop.yaml)
# on seeds 5800-5803 (+24.5 [+8.4, +37.7]), went twice to held-out seeds and did not show the
# effect there: its streams were often too easy (pretrained 73-100 mAP on 4 of 9 streams).
# The earlier probes, as overrides (with the wide-crop recipe as the factor's level):
#   "scene_overrides=[scenes=1, frames=45, \"objects.count=[2, 4]\"]" streams=4 seed=5800 (session 27's design)
#   "scene_overrides=[scenes=1, frames=32, \"objects.count=[3, 5]\"]" streams=4 seed=5900 (session 29)
#   "scene_overrides=[scenes=1, frames=30, \"objects.count=[4, 6]\"]" "adapt_overrides=[snapshot_curve=false, adapt.oracle_pose=false]"
#   "scene_overrides=[scenes=1, frames=40]" streams=3 "adapt_overrides=[snapshot_curve=false, adapt.oracle_pose=false]"
# Run: ossid experiment scenes/experiments/demo_dev.yaml --out runs/exp_demo_dev_obj35b --workers 2
name: demo_dev
description: >-
  The demo's design on development streams: OSSID (object-guard recipe) against the
  pretrained detector, the oracle and the full-frame estimator, on short single-scene streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=32, "objects.count=[3, 5]"]
adapt_overrides:
  [snapshot_curve=false, adapt.oracle_pose=false, adapt.finetune_every=16, adapt.round_samples=64]
variants: [baseline, zephyr, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle, ossid-zephyr]
ratios: [zephyr/baseline, ossid/baseline]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_object_guard.yaml]
streams: 5
seed: 6100
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
