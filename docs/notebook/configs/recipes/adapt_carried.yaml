# The support recipe (scenes/adapt_support.yaml) with carried labels (ossid.online.propagate,
# issue 14, session 33): at each frame end, an object accepted in an earlier frame of the
# scene but not in this one gets that pose, carried by the camera motion that two or more
# objects accepted in both frames agree on (within 2 cm), and it becomes a label without
# this frame's bars (propagate_bars: false; a target the bars rejected here is most often
# one half hidden, whose carried pose is right when its source was). Chosen on development
# streams only (seeds 5800-5802, scenes/experiments/support_dev.yaml with the settings as
# overrides): OSSID - pretrained +14.8 against +11.4 for the support recipe, 161 labels a
# stream against 122, at 90.6% precision against 94.3%; with the bars and a 5-frame window
# +12.1 (136 labels, 94.4%); docs/benchmarks.md, "Carried labels".
name: support_carried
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
  # at most this share of the posed model may lie behind the support plane (the table)
  support_threshold: 0.2
  support_margin_m: 0.01
  # carried labels: from any earlier frame of the scene (its streams are 50 frames)
  propagate_frames: 50
  propagate_tol_m: 0.02
  propagate_agree: 2
  propagate_bars: false
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  warmup_targets: 0
  # objects with fewer of their labels trained on are detected by the pretrained weights
  min_object_labels: 3
  transductive_epochs: 50
  transductive_lr_drops: [20, 40]
  seed: 0
