# `ossid demo` (`make demo`): OSSID (the shipped `ossid` recipe) against the pretrained
# detector, the full-frame estimator (ZePHyR-like) and the oracle (ground-truth labels,
# detection only, the same loop) on 5 short independent single-scene streams of the 21
# novel objects (32 frames of 3-5 objects, a round every 16 labels of 64 samples), with the
# shipped weights. Intervals: 95% bootstrap over the streams. Besides its table it draws the
# online learning curve and one frame's boxes before and after adaptation.
# Seeds 13300-13304: the registry's set `demo_ossid` (docs/heldout.yaml), declared before
# the first run. The demo's earlier design with the object_guard recipe ran on 12500-12504
# (set `demo_guard`); this reruns it: ossid experiment demo --out runs/demo_guard
#   --workers 2 seed=12500 "factors=[{key: adapt, label: recipe, levels: [object_guard]}]"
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
    levels: [ossid]
streams: 5
seed: 13300
