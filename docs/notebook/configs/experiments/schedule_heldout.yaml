# Held-out check of the demo's round schedule on the held-out sets' stream design: the
# wide-crop recipe with a round per 32 labels of 128 samples (scenes/adapt_wide_crop.yaml, as
# on sets 4 and 5) against a round per 16 labels of 64 samples
# (scenes/adapt_wide_crop_early.yaml, the demo's), each with its own oracle on the same
# schedule (detection only: the gap share). Fresh streams, seeds 12300-12305 (used for
# nothing else), 6 x 1 scene x 50 frames of 5-8 novel objects.
# Run: ossid experiment scenes/experiments/schedule_heldout.yaml --out runs/exp_schedule_heldout --workers 2
name: schedule_heldout
description: >-
  OSSID (wide-crop recipe) with a finetune round per 32 labels of 128 samples against one per
  16 labels of 64, each next to its oracle, on held-out streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline, ossid-oracle]
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_wide_crop.yaml, scenes/adapt_wide_crop_early.yaml]
streams: 6
seed: 12300
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
