# Development sweep of the frame-conflict rule (ossid/online/conflicts.py; issue 14, session
# 24) on the development streams (seeds 5600..; tuning only, never reported as results),
# with the appearance recipe (scenes/adapt_appearance.yaml). Labels of different objects of
# one frame whose masks overlap by half of the smaller mask or more claim the same pixels:
# keep the one whose pose agrees best in colour, or drop them all. The reference without the rule is
# scenes/experiments/appearance_dev.yaml's cell (bar 0.6, no warm-up).
# Run: ossid experiment scenes/experiments/conflict_dev.yaml --out runs/exp_conflict_dev
name: conflict_dev
description: >-
  OSSID with the appearance recipe and the frame-conflict rule (keep the best-agreeing label,
  or none), development streams.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_appearance.yaml
adapt_overrides: [snapshot_curve=false]
variants: [baseline, ossid]
differences: [ossid-baseline]
factors:
  - key: adapt.adapt.conflict_keep
    label: conflicting labels kept
    levels: [best, none]
  - key: adapt.adapt.conflict_overlap
    label: conflict overlap (of the smaller mask)
    levels: [0.5]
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
