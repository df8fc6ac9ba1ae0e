# The oracle (ground-truth labels, detection only) on the streams of the second held-out set
# of the wider pose region (scenes/experiments/crop_heldout2.yaml: seeds 10100-10105, 6 x 1
# scene x 50 frames, the same scene overrides, so the same bytes), run afterwards for the
# share of the baseline-to-oracle gap OSSID closes there. The oracle reads no crop setting
# (it searches no pose), so one run per stream serves both crop cells:
#   python bench/gap_share.py docs/experiments/crop_heldout2/results.json \
#       --oracle docs/experiments/crop_heldout2_oracle/results.json
# Run: ossid experiment scenes/experiments/crop_heldout2_oracle.yaml --out runs/exp_crop_heldout2_oracle --workers 2
name: crop_heldout2_oracle
description: >-
  The oracle (detection only) on the second held-out set's streams, for the gap share.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [oracle]
differences: []
factors:
  - key: adapt
    label: recipe
    levels: [scenes/adapt_appearance.yaml]
streams: 6
seed: 10100
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.n_templates=4]
