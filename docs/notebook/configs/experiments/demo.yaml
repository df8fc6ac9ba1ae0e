# `ossid demo` (`make demo`), the main job: OSSID with the object-guard recipe
# (scenes/adapt_object_guard.yaml: the wide-crop recipe, checked on three held-out sets, with
# the pretrained weights detecting the objects OSSID has fewer than 3 trained labels of) on
# short independent single-scene streams of the 21 novel objects, next to the pretrained
# detector, the full-frame estimator (ZePHyR-like) and the oracle (ground-truth labels,
# detection only, the same loop), with the shipped weights. Intervals: 95% bootstrap over the
# streams. The design (5 single-scene streams x 32 frames of 3-5 novel objects, a round every
# 16 labels of 64 samples) was chosen on development seeds (scenes/experiments/demo_dev.yaml;
# docs/benchmarks.md, "The object guard"). Its held-out runs so far, all reported there and
# in the README: the session-27 design (2-4 objects, the wide-crop recipe) on 4 x 45 frames
# (seeds 12000-12003: OSSID -2.3 [-16.0, +11.4], 17.6 minutes with setup), 4 x 32 (12100-12103:
# +8.5 [-5.5, +21.4]) and 5 x 32 (12200-12204: +6.4 [-2.1, +17.4]); none showed the gain above
# its interval's half-width. This design runs on fresh seeds again (12500..: used for nothing
# else). A test holds this file equal to demo_dev.yaml but for its name, description and seeds.
# Run: ossid demo (or: ossid experiment scenes/experiments/demo.yaml --out runs/demo --workers 2)
name: demo
description: >-
  OSSID (object-guard recipe) against the pretrained detector, the full-frame estimator and
  the oracle on short held-out single-scene streams of the 21 novel objects.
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
seed: 12500
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
