# `ossid demo` (`make demo`), the main job: OSSID with the wide-crop recipe
# (scenes/adapt_wide_crop.yaml, chosen on development streams and checked on two held-out
# sets) on short independent single-scene streams of the 21 novel objects, next to the
# pretrained detector, the full-frame estimator (ZePHyR-like) and the oracle (ground-truth
# labels, detection only), with the shipped weights. Intervals: 95% bootstrap over the streams.
# The design (single-scene streams of 2-4 novel objects, a round every 16 labels of 64
# samples) was chosen on development seeds (scenes/experiments/demo_dev.yaml, 4 x 45 frames:
# OSSID +24.5 [+8.4, +37.7] there). Its first held-out run (4 x 45 frames, seeds 12000-12003,
# from a fresh clone) gave OSSID -2.3 [-16.0, +11.4] and took 17.6 minutes with setup, over
# the demo's 15; the streams were then cut to 32 frames for time alone, on fresh seeds
# (12100-12103: +8.5 [-5.5, +21.4], the interval's half-width 13.4). Session 29 made a cold
# start cheaper (collision shapes only for the objects dropped) and, to narrow the interval,
# took 5 streams instead of 4 within the 15 minutes, on fresh seeds again (12200..: used for
# nothing else). A test holds this file equal to demo_dev.yaml but for its name,
# description, seeds, stream count and stream length.
# Run: ossid demo (or: ossid experiment scenes/experiments/demo.yaml --out runs/demo --workers 2)
name: demo
description: >-
  OSSID (wide-crop recipe) against the pretrained detector, the full-frame estimator and the
  oracle on short held-out single-scene streams of the 21 novel objects.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=32, "objects.count=[2, 4]"]
adapt_overrides:
  [snapshot_curve=false, adapt.oracle_pose=false, adapt.finetune_every=16, adapt.round_samples=64]
variants: [baseline, zephyr, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle, ossid-zephyr]
ratios: [zephyr/baseline, ossid/baseline]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_wide_crop.yaml]
streams: 5
seed: 12200
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
