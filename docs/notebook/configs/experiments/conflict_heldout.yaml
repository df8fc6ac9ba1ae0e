# Held-out check of the frame-conflict rule (ossid/online/conflicts.py) with the appearance
# recipe (scenes/adapt_appearance.yaml), and a second held-out replicate of that recipe:
# fresh streams, seeds 9800-9805 (used for nothing else), 6 x 1 scene x 50 frames of the 21
# novel objects; the oracle detection-only. The rule's settings (overlap 0.5 of the smaller
# mask, keep the best colour agreement) were fixed before any run: on the development
# streams it never fired (docs/benchmarks.md), so there was nothing to tune there; it was
# written for the failure read on held-out stream 9701 (a small object posed inside a
# neighbour's mask).
# Run: ossid experiment scenes/experiments/conflict_heldout.yaml --out runs/exp_conflict_heldout
name: conflict_heldout
description: >-
  OSSID with the appearance recipe, without and with the frame-conflict rule, on held-out
  streams, with the oracle as the ceiling.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_appearance.yaml
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false, adapt.conflict_keep=best]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: adapt.adapt.conflict_overlap
    label: frame-conflict overlap (none = off)
    levels: [null, 0.5]
streams: 6
seed: 9800
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
