# `ossid demo` (`make demo`): OSSID (the shipped `ossid` recipe) against the pretrained
# detector, the full-frame estimator (ZePHyR-like) and the oracle (ground-truth labels,
# detection only, the same loop) on 6 independent single-scene streams of the 21 novel
# objects (50 frames of 3-5 objects, a round every 16 labels of 64 samples), with the
# shipped weights. Intervals: 95% bootstrap over the streams. Besides its table it draws the
# online learning curve and one frame's boxes before and after adaptation.
# Seeds 14100-14105: the registry's set `demo_6x50` (docs/heldout.yaml), declared before
# the first run (issue 48). The earlier 5 x 32-frame design ran on 13300-13304 (`demo_ossid`,
# the `ossid` recipe) and on 12500-12504 (`demo_guard`, the object_guard recipe); rerun as
#   ossid experiment demo --out runs/demo_5x32 --workers 2 seed=13300 streams=5
#     "scene_overrides=[scenes=1, frames=32, objects.count=[3, 5]]"
#   (and for demo_guard: seed=12500 and
#     "factors=[{key: adapt, label: recipe, levels: [object_guard]}]")
# Run: ossid demo   (or: ossid experiment demo --out runs/demo --workers 2)
name: demo
description: >-
  OSSID against the pretrained detector, the full-frame estimator and the oracle on 6
  held-out single-scene streams of 50 frames of the 21 novel objects.
scene_overrides: [scenes=1, frames=50, "objects.count=[3, 5]"]
adapt_overrides:
  [snapshot_curve=false, adapt.oracle.pose=false, adapt.rounds.every=16, adapt.rounds.samples=64]
variants: [baseline, zephyr, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle, ossid-zephyr]
ratios: [zephyr/baseline, ossid/baseline]
factors:
  - key: adapt
    label: recipe
    levels: [ossid]
streams: 6
seed: 14100
