# The main job (`ossid demo`): OSSID on a small held-out stream of the novel objects (3 streams
# x 30 frames, seed 8000: used for nothing else), with the shipped weights, next to the
# pretrained detector, full-frame pose and the oracle; the bench's recipe
# (scenes/adapt_bench.yaml) on a shorter stream. Intervals: 95% bootstrap over the 3 streams.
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
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  warmup_targets: 128
  seed: 0
