# Held-out check of the coverage recipe (scenes/adapt_coverage.yaml, chosen on development
# seeds 5600-5602) against the bench's recipe (scenes/adapt_bench.yaml): the pretrained
# baseline, OSSID and the oracle (ground-truth labels, same loop; detection only) on fresh
# streams, seeds 9600-9605 (used for nothing else, nothing tuned on them): 6 streams x 1
# scene x 50 frames of the 21 novel objects, as the bench's 6 x 50.
# Run: ossid experiment scenes/experiments/recipe_heldout.yaml --out runs/exp_recipe_heldout
name: recipe_heldout
description: >-
  OSSID's online gain with the bench's acceptance recipe and with the coverage recipe
  (lower bars, no full-frame warm-up) on held-out streams, with the oracle as the ceiling.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_bench.yaml, scenes/adapt_coverage.yaml]
streams: 6
seed: 9600
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4, adapt.warmup_targets=0]
