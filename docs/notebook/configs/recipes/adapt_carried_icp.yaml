# The overlap recipe (scenes/adapt_carried_overlap.yaml) with its carried poses refined
# before their labels are made (issue 14, session 36): the camera motion carries a pose
# within propagate_tol_m (2 cm), and a pose a centimetre or two off draws its label's box
# beside the object, so the carried pose is first refined by point-to-point ICP onto this
# frame's depth in its projected box, correspondences up to 1 cm (adapt.propagate_icp_m).
# Chosen on development streams only (seeds 5800-5802): replayed on the overlap recipe's 87
# carried labels there, 1 cm turns 6 wrong labels right and 1 right one wrong (2 cm: 5 and
# 2); run in the loop on the same streams, +1.9 mAP and +1.2 points of precision paired
# against the overlap recipe; docs/benchmarks.md, "Carried poses refined by ICP".
name: support_carried_icp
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
  # the carried pose is refined by ICP onto this frame's depth (correspondences up to 1 cm)
  propagate_icp_m: 0.01
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  warmup_targets: 0
  # objects with fewer of their labels trained on are detected by the pretrained weights
  min_object_labels: 3
  transductive_epochs: 50
  transductive_lr_drops: [20, 40]
  seed: 0
