# The coverage recipe (issue 14, session 23): the bench's (scenes/adapt_bench.yaml) with a
# lower acceptance bar and no full-frame warm-up, chosen on the development streams
# (scenes/experiments/acceptance.yaml and acceptance_score.yaml, seeds 5600-5602;
# docs/benchmarks.md, "Acceptance bar"): joint rule, confidence > 0.1 and score > -25
# (the calibrated bars were 0.5 / -16.72), the detector's crop trusted from the first target
# (warmup_targets 0; the authors' YCB-V run uses 128). On the development streams: 180 labels
# per 50-frame stream at 78% precision, +13.5 [+7.1, +21.1] mAP over the pretrained detector,
# against 40 labels at 99% and +0.2 for the bench's bars. Held-out check
# (scenes/experiments/recipe_heldout.yaml, 6 fresh streams x 50 frames): 191 labels per
# stream at 63% precision, +3.2 [-5.7, +10.9] mAP (the bench's recipe +0.0 [-0.5, +0.4]);
# on the demo stream -16.7. Not adopted: the shipped recipes stay the bench's.
name: coverage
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
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  warmup_targets: 0
  transductive_epochs: 50
  transductive_lr_drops: [20, 40]
  seed: 0
