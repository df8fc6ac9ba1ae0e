# Development stream for tuning the online recipe (issue 14): 4 streams x 50 frames of the
# novel objects, a seed used for nothing else (`ossid generate scenes/ycbv_novel.yaml
# --out data/dev5252 --scenes 4 --frames 50 --seed 5252`). Settings are chosen here; the
# reported figures come from held-out streams (scenes/adapt_bench.yaml, scenes/adapt_demo.yaml).
name: dev
data: data/dev5252
split: test
variants: [baseline, zephyr, ossid, oracle]
detector: weights/detector_pretrain.pt
scorer: weights/scorer_pretrain.pt
snapshot_eval_stride: 10
adapt:
  n_templates: 10
  finetune_every: 32
  seed: 0
