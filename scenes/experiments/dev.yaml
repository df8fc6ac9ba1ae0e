# The development streams of a recipe (tune here, never on a held-out set): baseline (the
# pretrained detector), OSSID and the oracle on N single-scene streams of 50 frames of the 21 novel objects; results.json carries the
# paired differences, the gap share (OSSID - baseline over oracle - baseline) and the label
# precision, each with its 95% bootstrap interval over the streams. Seeds 5800.. are the
# registry's development range (docs/heldout.yaml): anything may be tuned on them.
# Run: ossid experiment dev --out runs/dev --workers 2 "factors=[{key: adapt.adapt.KEY, levels: [A, B]}]"
name: dev
description: >-
  A recipe against the pretrained detector and the oracle on the development streams: the
  online mAP gain, the share of the oracle's gap it closes and its label precision.
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle.pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: adapt
    label: recipe
    levels: [ossid]
streams: 3
seed: 5800
