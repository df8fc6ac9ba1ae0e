# The main job (`ossid demo`): OSSID on a small held-out stream of the novel objects, with
# the shipped weights, next to the pretrained detector, full-frame pose and the oracle.
name: demo
data: runs/demo/data
split: test
variants: [baseline, zephyr, ossid, oracle]
detector: weights/detector_pretrain.pt
scorer: weights/scorer_pretrain.pt
snapshot_eval_stride: 2
adapt:
  n_templates: 10
  finetune_every: 4   # a short stream (~10 labels): the paper's 32 would never finetune
  seed: 0
