# The object-guard recipe (issue 14, session 30): the wide-crop recipe
# (scenes/adapt_wide_crop.yaml) with adapt.min_object_labels: 3. An object is detected by the
# finetuned weights only once they have trained on 3 of its pseudo-labels; before that, and
# for the objects OSSID never labels, the pretrained weights detect it (its crop for the pose
# search, its recorded box). Rounds that learned the stream's other objects cost the objects
# OSSID had few labels of: per object on the development streams (97 objects of 23 runs),
# those with 0, 1-4 and 5-10 labels lost 15.5, 21.6 and 37.6 AP on average (27 objects),
# those with more gained 20.5-23.4 (70). Chosen on the development streams only (seeds 5800-5803,
# 5900-5903, 6100-6104; docs/benchmarks.md, "The object guard"): a replay of their recorded
# runs put 3 ahead of 0, 1, 5, 8, 12, 16, 24 and 32 labels, then runs with the guard in the
# loop checked it. Held-out check: scenes/experiments/guard_heldout.yaml.
name: object_guard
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
  # objects with fewer of their labels trained on are detected by the pretrained weights
  min_object_labels: 3
  transductive_epochs: 50
  transductive_lr_drops: [20, 40]
  seed: 0
