# The object-guard recipe (scenes/adapt_object_guard.yaml) with a lower colour bar,
# adapt.appearance_threshold 0.5 for 0.6 (issue 14, session 31). On the guard's development
# streams (seeds 5800-5802), 22% of the targets had a right pose in the detector's crop that
# the loop rejected, most of them by the colour bar 0.6 alone (bench/coverage_funnel.py);
# offline, 0.5 kept a fifth more labels at the same precision. Chosen on development streams
# only (scenes/experiments/coverage_dev.yaml, seeds 5800-5802; and the demo's development
# streams 6100-6104; docs/benchmarks.md, "The colour bar and coverage"). Held-out check:
# scenes/experiments/coverage_heldout.yaml (fresh set 8) and colour_bar_set4/5.yaml (sets 4,
# 5, 7): pooled over 24 streams +18.6 [+15.3, +22.0] mAP, gap share 60.7% [51.0, 72.3], the
# guard +16.5 and 53.8% on the same streams.
name: colour_bar_05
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
  appearance_threshold: 0.5
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  warmup_targets: 0
  # objects with fewer of their labels trained on are detected by the pretrained weights
  min_object_labels: 3
  transductive_epochs: 50
  transductive_lr_drops: [20, 40]
  seed: 0
