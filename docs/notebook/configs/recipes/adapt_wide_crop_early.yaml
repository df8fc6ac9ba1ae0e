# The wide-crop recipe (scenes/adapt_wide_crop.yaml) with the demo's round schedule: a
# finetune round every 16 new labels, of at most 64 samples (the same 4 samples per new
# label, rounds twice as early and half as large). On development streams it gave OSSID
# +7.6 [+2.3, +11.2] mAP against -0.5 [-12.2, +9.0] with a round per 32 labels of 128
# (3 x 40 frames of 5-8 objects, seeds 5800-5802, scenes/experiments/gate_dev.yaml and
# demo_dev.yaml's second probe) and +24.5 on the demo's development design. Checked on fresh
# streams by scenes/experiments/schedule_heldout.yaml.
name: wide_crop_early
data: data/bench7000
split: test
variants: [baseline, zephyr, ossid, ossid_conf_filter, oracle, transductive]
detector: weights/detector_pretrain.pt
scorer: weights/scorer_pretrain.pt
full_frame_sampling: coarse
snapshot_eval_stride: 10
adapt:
  n_templates: 10
  # boxes scoring at or above this join the top box in the pose region (each enlarged 1.2x)
  crop_score: 0.2
  accept_on: joint
  threshold: 0.1
  score_threshold: -25.0
  # the colour agreement of the pose (ossid.pose.confidence) must exceed this
  appearance_threshold: 0.6
  finetune_every: 16
  round_samples: 64
  lr: 1.0e-3
  warmup_targets: 0
  transductive_epochs: 50
  transductive_lr_drops: [20, 40]
  seed: 0
