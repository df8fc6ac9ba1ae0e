# The wide-crop recipe (issue 14, session 25): the appearance recipe
# (scenes/adapt_appearance.yaml: joint rule, confidence > 0.1, score > -25, colour agreement
# > 0.6, no full-frame warm-up) with every detector box scoring >= 0.2 in the pose region
# (adapt.crop_score; the paper's 0.5), so the pose search sees the target more often when
# the top box is wrong; the colour bar keeps the labels precise. Chosen on the development
# streams (seeds 5600-5602, scenes/experiments/crop_dev.yaml; docs/benchmarks.md, "The pose
# region"): crop score 0.5 / 0.2 / 0.05 x enlargement 1.2 / 1.6; the best, 0.2 and 1.2,
# gained +17.5 [+12.8, +26.0] mAP there from 142 labels per 50-frame stream at 98.6%
# (the appearance recipe: +12.2 from 113). Checked on fresh streams
# (scenes/experiments/crop_heldout.yaml, crop_heldout2.yaml). Pose time per frame about
# doubles (the crops are larger).
name: wide_crop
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
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  warmup_targets: 0
  transductive_epochs: 50
  transductive_lr_drops: [20, 40]
  seed: 0
