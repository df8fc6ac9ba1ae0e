# The benchmark behind the OSSID issue's figures: all six variants on 6 streams x 50 frames
# of the 21 novel objects (`ossid generate scenes/ycbv_novel.yaml --out data/ycbv_novel`,
# seed 2000), the paper's settings (32 labels per finetune round, lr 1e-4, batch 8).
name: bench
data: data/ycbv_novel
split: test
variants: [baseline, zephyr, ossid, ossid_conf_filter, oracle, transductive]
detector: weights/detector_pretrain.pt
scorer: weights/scorer_pretrain.pt
snapshot_eval_stride: 5
adapt:
  n_templates: 10
  finetune_every: 32
  seed: 0
