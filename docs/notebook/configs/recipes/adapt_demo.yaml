# The demo's recipe until session 27 (`ossid demo` now runs scenes/experiments/demo.yaml):
# the bench's recipe (scenes/adapt_bench.yaml) on the old demo stream, 3 scenes x 30 frames
# of scenes/ycbv_novel.yaml as one stream, seed 8000 (`ossid generate scenes/ycbv_novel.yaml
# --out runs/demo/data --scenes 3 --frames 30 --seed 8000`, then `ossid adapt
# scenes/adapt_demo.yaml`), with the shipped weights, next to the pretrained detector,
# full-frame pose and the oracle. Kept for bench/kill_resume.py and the documented runs
# (docs/benchmarks.md). Intervals: 95% bootstrap over the 3 scenes.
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
