# The OSSID recipe: what `ossid adapt`, `ossid demo`, `ossid experiment` and
# `ossid.testbed.run_variant` run by default, and what `AdaptConfig()` / `ExperimentConfig()`
# hold (a test keeps the three equal). Each setting below is the dataclass default; they are
# written out so that this file reads as the recipe. Stage by stage (docs/method.md):
# - pose in the detector's crop: the top box's region first, kept where its pose passes every
#   filter below; else the region of the top box and every box scoring >= 0.2 (issue 37);
# - a pose becomes a pseudo-label when its confidence > 0.1 and its score > -25 (joint),
#   its colour agreement > 0.5 and at most 20% of the posed model lies behind the table;
# - labels carried across the frames of a static scene by the camera motion that two accepted
#   objects agree on (2 cm), refined by ICP onto the frame's depth (1 cm), dropped where they
#   claim 10% of a frame label's pixels; of two own labels of a frame that claim half of
#   the smaller one's pixels, the better-scored pose's is kept (issue 38); a target whose
#   label is a carried one outputs the carried pose (issue 49);
# - a round every 32 labels on the new ones plus older ones up to 128 samples, lr 1e-3, the
#   scene backbone's stem and stride-4 block frozen (issue 48);
# - objects the finetuned weights trained on fewer than 3 labels of are detected by the
#   pretrained weights (the object guard);
# - without a per-frame list (targets inventory or library), an object whose pose passed no
#   filter in 3 searched frames of its scene is judged absent there: its queries are
#   skipped, the 4th, 12th, 28th, ... searched anyway (issue 49; nothing is skipped in the
#   listed setting).
# Held-out figures: docs/results.md. Its history (how each setting was chosen): docs/notebook/.
name: ossid
variants: [baseline, zephyr, ossid, oracle]
detector: weights/detector_pretrain.pt
scorer: weights/scorer_pretrain.pt
full_frame_sampling: coarse
snapshot_eval_stride: 10
adapt:
  n_templates: 10
  seed: 0
  crop:
    score: 0.2
    cascade: true
  accept:
    quantity: joint
    threshold: 0.1
    score_threshold: -25.0
    colour: 0.5
    support: 0.2
    support_margin_m: 0.01
  carry:
    frames: 50
    tol_m: 0.02
    agree: 2
    filters: false
    icp_m: 0.01
    output: true
  resolve:
    overlap: 0.1
    own: 0.5
  rounds:
    every: 32
    samples: 128
    lr: 1.0e-3
    freeze_at: 2
  policy:
    warmup_targets: 0
    min_object_labels: 3
  presence:
    after: 3
    explore: 4
    explore_backoff: 2.0
