# The main job (`ossid demo`): OSSID on a small held-out stream of the novel objects (3 streams
# x 30 frames, seed 8000: used for nothing else; `ossid demo --frames 50` gives the bench's
# stream length, ~2x the time), with the shipped weights, next to the pretrained detector,
# full-frame pose and the oracle; the bench's recipe (scenes/adapt_bench.yaml). Intervals:
# 95% bootstrap over the 3 streams.
name: demo
data: runs/demo/data
split: test
variants: [baseline, zephyr, ossid, oracle]
detector: weights/detector_pretrain.pt
scorer: weights/scorer_pretrain.pt
# the full frame (zephyr, warm-up, conf-filter fallback, transductive labels) at the coarse
# sampling: at equal sampling it took 1.5 s per target (9.5 s per frame) on the bench stream
full_frame_sampling: coarse
snapshot_eval_stride: 5
adapt:
  n_templates: 10
  accept_on: joint
  # the joint rule's confidence bar, chosen on the development streams (bench/dev_sweep.sh,
  # docs/benchmarks.md): the scorer's calibrated 0.606 (95% precise on calibration data,
  # a margin) accepted 220 labels at 98% there, 0.5 accepted 454 at 95%; the score bar
  # stays the calibrated one
  threshold: 0.5
  # poses searched on the full frame (warm-up, conf-filter fallback, transductive labels)
  # meet the scorer's full-frame calibration instead (full_frame_threshold unset: the joint
  # confidence bar 0.601 of `calibrate-scorer --region full --full-frame-sampling coarse`,
  # weights/scorer_pretrain.json): at 0.5 the development streams' full-frame labels were
  # 62% precise (13, coarse sampling), their crop labels 99.7% (311)
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  # all layers train (adapt.finetune_layers: all, the default). Heads only (the encoders
  # frozen) gained +3.5 online mAP for OSSID on the development streams but lost on the
  # held-out bench (OSSID 14.7 against 18.8; the oracle 22.5 against 50.3 on its first
  # 1153 targets), where the pretrained encoders see the novel objects worst
  # (docs/benchmarks.md, session 21)
  warmup_targets: 128
  seed: 0
