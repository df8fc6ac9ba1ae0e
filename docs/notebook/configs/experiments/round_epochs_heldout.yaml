# Held-out check of adapt.round_epochs (4 passes over each round's samples, chosen on the
# development streams by scenes/experiments/round_epochs.yaml: OSSID +20.5 [+12.7, +28.3]
# there against +12.2 with one pass) with the appearance recipe (scenes/adapt_appearance.yaml),
# on fresh streams, seeds 9900-9905 (used for nothing else), 6 x 1 scene x 50 frames; one
# pass is the third held-out replicate of the appearance recipe. No oracle (time).
# Run: ossid experiment scenes/experiments/round_epochs_heldout.yaml --out runs/exp_round_epochs_heldout
name: round_epochs_heldout
description: >-
  OSSID with the appearance recipe, one or four passes over each finetune round's samples,
  on held-out streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_appearance.yaml
adapt_overrides: [snapshot_curve=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt.adapt.round_epochs
    label: passes over each round's samples
    levels: [1, 4]
streams: 6
seed: 9900
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
