# The carried-label recipe (scenes/adapt_carried.yaml) with one more test for a carried label
# (issue 14, session 35): one pixel belongs to one object, so a carried label whose visible
# mask overlaps a label already made in its frame (the frame's own labels first) by a tenth
# of the smaller mask or more is dropped (adapt.propagate_overlap). Chosen on development
# streams only (seeds 5800-5802): replayed on the carried recipe's labels there
# (bench/carried_sources.py), 22 of its 103 carried labels overlap an own label by 0.1 or
# more and 18 of those 22 are wrong; docs/benchmarks.md, "Carried labels that claim an own
# label's pixels".
name: support_carried_overlap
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
  # a carried label claiming 10% of a frame label's pixels (of the smaller mask) is dropped
  propagate_overlap: 0.1
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  warmup_targets: 0
  # objects with fewer of their labels trained on are detected by the pretrained weights
  min_object_labels: 3
  transductive_epochs: 50
  transductive_lr_drops: [20, 40]
  seed: 0
