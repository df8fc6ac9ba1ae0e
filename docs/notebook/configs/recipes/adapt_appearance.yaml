# The appearance recipe (issue 14, session 24): the coverage recipe's bars
# (scenes/adapt_coverage.yaml: joint rule, confidence > 0.1, score > -25, no full-frame
# warm-up) with the pose's colour agreement in the acceptance (adapt.appearance_threshold):
# the share of the posed model's depth inliers whose observed hue matches the model's own
# colour there. Chosen on the development streams (seeds 5600-5602,
# scenes/experiments/appearance_dev.yaml; docs/benchmarks.md, "Appearance in the
# acceptance"): bars 0.4 / 0.5 / 0.6 x warm-up 0 / 128; the best, 0.6 and no warm-up, gained
# +12.2 [+9.9, +16.5] mAP there from 113 labels per 50-frame stream at 98.8% precision (the
# coverage recipe: 180 at 78%, +13.5). Checked on fresh streams
# (scenes/experiments/appearance_heldout.yaml).
name: appearance
data: data/bench7000
split: test
variants: [baseline, zephyr, ossid, ossid_conf_filter, oracle, transductive]
detector: weights/detector_pretrain.pt
scorer: weights/scorer_pretrain.pt
full_frame_sampling: coarse
snapshot_eval_stride: 10
adapt:
  n_templates: 10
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
