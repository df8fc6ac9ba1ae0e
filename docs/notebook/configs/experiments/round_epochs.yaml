# Development sweep of the learner (issue 14, session 24; seeds 5600..: tuning only): passes
# over each finetune round's samples (adapt.round_epochs), for OSSID with the appearance
# recipe and for the oracle labelling 30% of the targets (correct labels at about OSSID's
# count, which gained only +3.8 on held-out streams: scenes/experiments/label_count.yaml).
# Run: ossid experiment scenes/experiments/round_epochs.yaml --out runs/exp_round_epochs
name: round_epochs
description: >-
  OSSID (appearance recipe) and the oracle on 30% of the targets, against the passes over
  each finetune round's samples, development streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_appearance.yaml
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false, adapt.oracle_fraction=0.3]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline]
factors:
  - key: adapt.adapt.round_epochs
    label: passes over each round's samples
    levels: [1, 4]
streams: 3
seed: 5600
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
