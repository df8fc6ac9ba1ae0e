# Held-out check of the wider pose region (adapt.crop_score 0.2: every box the detector
# scores >= 0.2 joins the crop, with the top box; chosen on the development streams by
# scenes/experiments/crop_dev.yaml: OSSID +17.5 [+12.8, +26.0] there against +12.2 at 0.5,
# 142 labels per stream against 113, both ~99% precise) with the appearance recipe
# (scenes/adapt_appearance.yaml), on fresh streams, seeds 10000-10005 (used for nothing
# else), 6 x 1 scene x 50 frames; crop_score 0.5 is the fourth held-out replicate of the
# appearance recipe. The oracle runs detection only (the gap share); ZePHyR-like (the full
# frame, no detector) for the pose AR, run after the others by the same command.
# Run: ossid experiment scenes/experiments/crop_heldout.yaml --out runs/exp_crop_heldout --workers 2
name: crop_heldout
description: >-
  OSSID with the appearance recipe, the detector's boxes scoring >= 0.5 or >= 0.2 in the pose
  region, on held-out streams, with the oracle and the full-frame estimator.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_appearance.yaml
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid, oracle, zephyr]
differences: [ossid-baseline, oracle-baseline, ossid-oracle, ossid-zephyr]
factors:
  - key: adapt.adapt.crop_score
    label: score to join the crop
    levels: [0.5, 0.2]
streams: 6
seed: 10000
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
  levels: [[0.5, 0.2]]
