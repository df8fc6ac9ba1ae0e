# The benchmark behind the OSSID issue's figures: all six variants on 6 streams x 50 frames
# of the 21 novel objects (`ossid generate scenes/ycbv_novel.yaml --out data/ycbv_novel`,
# seed 2000), the paper's online settings (32 labels per finetune round, one epoch over all
# labels, lr 1e-4, batch 8). Two deviations, for this 2-core CPU's time: the oracle (a label
# for every target, ~1500) finetunes every 128 labels instead of 32 (its rounds grow with all
# labels so far: 32 would cost ~40,000 sample-steps), and transductive trains 10 epochs
# (lr / 10 at 4 and 8) instead of the paper's 50 (lr / 10 at 20 and 40).
# Variants can run as separate commands into one RUN_DIR (`variants=[zephyr]`): they share
# identical pose searches through RUN_DIR/pose_cache, and a last run with all six assembles
# the table from the finished ones.
name: bench
data: data/ycbv_novel
split: test
variants: [baseline, zephyr, ossid, ossid_conf_filter, oracle, transductive]
detector: weights/detector_pretrain.pt
scorer: weights/scorer_pretrain.pt
snapshot_eval_stride: 10
adapt:
  n_templates: 10
  finetune_every: 32
  oracle_finetune_every: 128
  transductive_epochs: 10
  transductive_lr_drops: [4, 8]
  seed: 0
