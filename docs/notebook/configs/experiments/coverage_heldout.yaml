# Held-out check of the colour bar 0.5 (scenes/adapt_colour_bar.yaml: the object-guard
# recipe with adapt.appearance_threshold 0.5) against the object-guard recipe (0.6), each
# next to its oracle on the same schedule (detection only: the gap share), on the held-out
# sets' stream design. Fresh streams, seeds 12600-12605 (set 8, used for nothing else), 6 x 1
# scene x 50 frames of 5-8 novel objects; a round per 32 labels of 128 samples.
# Run: ossid experiment scenes/experiments/coverage_heldout.yaml --out runs/exp_coverage_heldout --workers 2
name: coverage_heldout
description: >-
  OSSID with the colour bar 0.5 against the object-guard recipe (0.6), each next to its
  oracle, on held-out streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_object_guard.yaml, scenes/adapt_colour_bar.yaml]
streams: 6
seed: 12600
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
