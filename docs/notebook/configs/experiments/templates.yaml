# The paper's Table II question under online learning (issue 16): the detector matching 10
# or 160 of its templates (of 42 views x 6 in-plane rotations), for the pretrained detector,
# OSSID and the oracle (detection only). The paper (LM-O): DTOID 10 -> 160 templates
# raises mAP and costs 50 -> 430 ms; both gain from online learning.
# Streams: 1 scene x 50 frames each, seeds 9500.. (used for nothing else). Bench recipe.
# Run: ossid experiment scenes/experiments/templates.yaml --out runs/exp_templates
name: templates
description: >-
  10 against 160 detector templates: pretrained, OSSID and the oracle, online mAP and time.
scene: scenes/ycbv_novel.yaml
scene_overrides: [scenes=1, frames=50]
adapt: scenes/adapt_bench.yaml
adapt_overrides: [snapshot_curve=false, adapt.oracle_pose=false]
variants: [baseline, ossid, oracle]
differences: [ossid-baseline, oracle-baseline]
factors:
  - key: adapt.adapt.n_templates
    label: detector templates
    levels: [10, 160]
streams: 3
seed: 9500
tiny:
  streams: 2
  scene_overrides:
    [frames=2, camera.width=128, camera.height=96, camera.fx=150, camera.fy=150,
     camera.cx=63.5, camera.cy=47.5, "camera.radius_m=[0.6, 0.8]", "objects.count=[3, 3]",
     "distractors.count=[1, 1]", sensor.depth.enabled=false, sensor.rgb.enabled=false]
  adapt_overrides:
    [adapt.finetune_every=2, adapt.round_samples=4, adapt.warmup_targets=0]
  levels: [[4, 8]]
