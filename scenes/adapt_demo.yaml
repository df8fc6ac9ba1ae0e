# The main job (`ossid demo`): OSSID on a small held-out stream of the novel objects (3 streams
# x 30 frames, seed 8000: used for nothing else; `ossid demo --frames 50` gives the bench's
# stream length, ~2x the time), with the shipped weights, next to the pretrained detector,
# full-frame pose and the oracle; the appearance recipe (scenes/adapt_appearance.yaml: the
# joint rule's bars 0.1 / -25, the pose's colour agreement > 0.6, no full-frame warm-up;
# chosen on development streams, checked on held-out ones). Intervals: 95% bootstrap over
# the 3 streams.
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
  # the appearance recipe's bars (scenes/adapt_appearance.yaml, docs/benchmarks.md,
  # "Appearance in the acceptance"): low geometric bars, and the colour agreement of the
  # pose (ossid.pose.confidence) above 0.6, which rejects a model fitted onto another object
  threshold: 0.1
  score_threshold: -25.0
  appearance_threshold: 0.6
  finetune_every: 32
  round_samples: 128
  lr: 1.0e-3
  # all layers train (adapt.finetune_layers: all, the default). Heads only (the encoders
  # frozen) gained +3.5 online mAP for OSSID on the development streams but lost on the
  # held-out bench (OSSID 14.7 against 18.8; the oracle 22.5 against 50.3 on its first
  # 1153 targets), where the pretrained encoders see the novel objects worst
  # (docs/benchmarks.md, session 21)
  # the detector's crop is trusted from the first target (the bench's recipe poses the
  # first 128 on the full frame)
  warmup_targets: 0
  seed: 0
