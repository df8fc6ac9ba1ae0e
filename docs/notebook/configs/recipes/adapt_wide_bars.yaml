# The support recipe (scenes/adapt_support.yaml) with wider score and colour bars (issue 14,
# session 33): once the support-plane test removes the poses fitted onto the table, the
# precision it bought is spent on more labels. Chosen on development streams only
# (bench/coverage_funnel.py --grid on the support recipe's recorded runs of seeds 5800-5802
# and 6100-6104: score -30 and colour 0.4 accept 433 and 455 poses at 94.2% and 97.1% right,
# against 366 and 419 at 94.5% and 97.9% with the support recipe's -25 and 0.5;
# docs/benchmarks.md, "Wider bars behind the support test"). Not adopted: in the loop on the
# same 8 development streams it made 8-20% more labels at 93.7-96.4% precision and changed
# OSSID's mAP by -0.4 a stream against the support recipe (+0.2 and -0.7 on the two sets).
name: support_wide_bars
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
  score_threshold: -30.0
  # the colour agreement of the pose (ossid.pose.confidence) must exceed this
  appearance_threshold: 0.4
  # at most this share of the posed model may lie behind the support plane (the table)
  support_threshold: 0.2
  support_margin_m: 0.01
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  warmup_targets: 0
  # objects with fewer of their labels trained on are detected by the pretrained weights
  min_object_labels: 3
  transductive_epochs: 50
  transductive_lr_drops: [20, 40]
  seed: 0
