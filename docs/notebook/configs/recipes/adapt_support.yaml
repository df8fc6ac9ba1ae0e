# The colour-bar recipe (scenes/adapt_colour_bar.yaml) with the support-plane test
# (ossid.pose.support, issue 14, session 32): a pose becomes a label only when at most 20% of
# the posed model's surface lies more than 1 cm behind the frame's largest depth plane (the
# table). On the held-out set 8, most wrong labels were one object posed flat onto the
# table in nearly every frame (a box-shaped model on a table of its colour): its body then
# lies inside the table. Chosen on development streams only (bench/support_replay.py on the
# recorded labels of seeds 5800-5802 and 6100-6104: margin 0.01 m, share 0.2 dropped 182 of
# 259 wrong labels and 10 of 1755 right ones; docs/benchmarks.md, "The support plane").
name: support_plane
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
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  warmup_targets: 0
  # objects with fewer of their labels trained on are detected by the pretrained weights
  min_object_labels: 3
  transductive_epochs: 50
  transductive_lr_drops: [20, 40]
  seed: 0
