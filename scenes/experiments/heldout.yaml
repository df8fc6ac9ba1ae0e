# The held-out check of a recipe: baseline (the pretrained detector), OSSID and the oracle on
# N single-scene streams of 50 frames of the 21 novel objects; results.json carries the
# paired differences, the gap share (OSSID - baseline over oracle - baseline) and the label
# precision, each with its 95% bootstrap interval over the streams.
# A fresh set goes into docs/heldout.yaml (seeds, recipe) BEFORE it runs; a set that has
# judged one recipe is no longer fresh for the next. Choose recipes on the `dev` experiment.
# Run: ossid experiment heldout --out runs/heldout_setN --workers 2 seed=SEED [streams=N]
name: heldout
description: >-
  A recipe against the pretrained detector and the oracle on fresh held-out streams: the
  online mAP gain, the share of the oracle's gap it closes and its label precision.
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle.pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: adapt
    label: recipe
    levels: [ossid]
streams: 6
seed: 13400
