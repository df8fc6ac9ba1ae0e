# `ossid demo` (`make demo`): OSSID against the pretrained detector, the full-frame
# estimator (ZePHyR-like) and the oracle (ground-truth labels, detection only, the same
# loop) on 5 short independent single-scene streams of the 21 novel objects (32 frames of
# 3-5 objects, a round every 16 labels of 64 samples), with the shipped weights. Intervals:
# 95% bootstrap over the streams. Recipe: object_guard (the demo's until issue 36, item 3
# moves it to the `ossid` recipe on new seeds, registered in docs/heldout.yaml first).
# Its seeds 12500-12504 are the registry's set `demo_guard`.
# Run: ossid demo   (or: ossid experiment demo --out runs/demo --workers 2)
name: demo
description: >-
  OSSID against the pretrained detector, the full-frame estimator and the oracle on short
  held-out single-scene streams of the 21 novel objects.
scene_overrides: [scenes=1, frames=32, "objects.count=[3, 5]"]
adapt_overrides:
  [snapshot_curve=false, adapt.oracle.pose=false, adapt.rounds.every=16, adapt.rounds.samples=64]
variants: [baseline, zephyr, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle, ossid-zephyr]
ratios: [zephyr/baseline, ossid/baseline]
factors:
  - key: adapt
    label: recipe
    levels: [object_guard]
streams: 5
seed: 12500
