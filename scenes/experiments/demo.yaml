# `ossid demo` (`make demo`), the main job: OSSID with the wide-crop recipe
# (scenes/adapt_wide_crop.yaml, chosen on development streams and checked on two held-out
# sets) on short independent single-scene streams of the 21 novel objects, next to the
# pretrained detector, the full-frame estimator (ZePHyR-like) and the oracle (ground-truth
# labels, detection only), with the shipped weights. Seeds 12000.. are used for nothing else.
# The design (4 streams x 45 frames, 2-4 novel objects per stream, a round every 16 labels of
# 64 samples: what fits the demo's 15 minutes on 2 cores and still gives OSSID rounds) was
# chosen on development seeds: this file is scenes/experiments/demo_dev.yaml on other seeds
# (a test holds them equal); the demo's own numbers were first seen after it was fixed.
# Run: ossid demo (or: ossid experiment scenes/experiments/demo.yaml --out runs/demo --workers 2)
name: demo
description: >-
  OSSID (wide-crop recipe) against the pretrained detector, the full-frame estimator and the
  oracle on short held-out single-scene streams of the 21 novel objects.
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
seed: 12000
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
