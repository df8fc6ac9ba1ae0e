#!/usr/bin/env bash
# The development sweep behind the online recipe (issue 14), on the development streams of
# scenes/adapt_dev.yaml (data/dev5252; never reported as a result). One run folder per setting
# under runs/dev/, sharing runs/dev/pose_cache; each prints its table. Usage:
#   bash bench/dev_sweep.sh NAME [NAME ...]   (names below; all when none given)
# Replay data (pretrain objects): ossid generate scenes/pretrain.yaml --out data/replay1400 --scenes 10 --frames 5 --seed 1400
# Runs before session 21 used a scorer without the full-frame calibration: their full-frame
# poses met adapt.threshold; to repeat one now, add adapt.full_frame_threshold=<its threshold>
# (unset, the shipped scorer's full-frame bar applies).
set -euo pipefail
declare -A RUNS=(
  [baseline]="variants=[baseline]"
  [oracle_lr1e-3_b128]="variants=[oracle] adapt.lr=1e-3 adapt.round_samples=128"
  [oracle_lr1e-4_b128]="variants=[oracle] adapt.lr=1e-4 adapt.round_samples=128"
  [ossid_lr1e-3_w0]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.round_samples=128"
  [ossid_lr1e-3_w128]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.round_samples=128 adapt.warmup_targets=128"
  [ossid_lr3e-4_w128]="variants=[ossid] adapt.accept_on=joint adapt.lr=3e-4 adapt.round_samples=128 adapt.warmup_targets=128"
  [ossid_lr1e-3_w256]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.round_samples=128 adapt.warmup_targets=256"
  [conf_lr1e-3_w128]="variants=[ossid_conf_filter] adapt.accept_on=joint adapt.lr=1e-3 adapt.round_samples=128 adapt.warmup_targets=128"
  [ossid_lr3e-4_w128_t55]="variants=[ossid] adapt.accept_on=joint adapt.lr=3e-4 adapt.round_samples=128 adapt.warmup_targets=128 adapt.threshold=0.55"
  [conf_lr3e-4_w128]="variants=[ossid_conf_filter] adapt.accept_on=joint adapt.lr=3e-4 adapt.round_samples=128 adapt.warmup_targets=128"
  [ossid_lr1e-3_w128_r64]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.round_samples=128 adapt.warmup_targets=128 adapt.replay_data=data/replay1400 adapt.replay_samples=64"
  [ossid_lr3e-4_w128_r64]="variants=[ossid] adapt.accept_on=joint adapt.lr=3e-4 adapt.round_samples=128 adapt.warmup_targets=128 adapt.replay_data=data/replay1400 adapt.replay_samples=64"
  [conf_lr1e-3_w128_r64]="variants=[ossid_conf_filter] adapt.accept_on=joint adapt.lr=1e-3 adapt.round_samples=128 adapt.warmup_targets=128 adapt.replay_data=data/replay1400 adapt.replay_samples=64"
  [ossid_lr1e-4_w128]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-4 adapt.round_samples=128 adapt.warmup_targets=128"
  [ossid_conf_lr1e-3_w0]="variants=[ossid] adapt.accept_on=confidence adapt.lr=1e-3 adapt.round_samples=128"
  [ossid_lr1e-3_w128_e8]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.finetune_every=8 adapt.round_samples=128"
  [ossid_lr1e-3_w128_e8_b64]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.finetune_every=8 adapt.round_samples=64"
  [ossid_lr1e-3_w128_e16]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.finetune_every=16 adapt.round_samples=128"
  [oracle_lr1e-3_e8_b64]="variants=[oracle] adapt.lr=1e-3 adapt.finetune_every=8 adapt.round_samples=64"
  [ossid_lr1e-3_w128_d2]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.round_samples=128 adapt.distill=2 adapt.distill_weight=1.0"
  [ossid_lr1e-3_w128_d2_w01]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.round_samples=128 adapt.distill=2 adapt.distill_weight=0.1"
  [oracle_lr1e-3_b128_d2]="variants=[oracle] adapt.lr=1e-3 adapt.round_samples=128 adapt.distill=2 adapt.distill_weight=1.0"
  [oracle_lr1e-3_b128_f020]="variants=[oracle] adapt.lr=1e-3 adapt.round_samples=128 adapt.oracle_fraction=0.2"
  [ossid_lr1e-3_w128_t50]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.round_samples=128 adapt.threshold=0.5"
  [ossid_lr1e-3_w128_t45]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.round_samples=128 adapt.threshold=0.45"
  [ossid_t50_coarse]="variants=[ossid] full_frame_sampling=coarse adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.round_samples=128 adapt.threshold=0.5 adapt.full_frame_threshold=0.5"
  [ossid_t50_coarse_heads]="variants=[ossid] full_frame_sampling=coarse adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.round_samples=128 adapt.threshold=0.5 adapt.finetune_layers=heads adapt.full_frame_threshold=0.5"
  [oracle_lr1e-3_b128_heads]="variants=[oracle] adapt.lr=1e-3 adapt.round_samples=128 adapt.finetune_layers=heads"
  [ossid_t50_coarse_heads_ff]="variants=[ossid] full_frame_sampling=coarse adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.round_samples=128 adapt.threshold=0.5 adapt.finetune_layers=heads adapt.full_frame_threshold=0.6015"
  [ossid_lr1e-3_w128_t50_d2]="variants=[ossid] adapt.accept_on=joint adapt.lr=1e-3 adapt.warmup_targets=128 adapt.round_samples=128 adapt.threshold=0.5 adapt.distill=2"
)
names=("$@")
[ ${#names[@]} -eq 0 ] && names=("${!RUNS[@]}")
mkdir -p runs/dev
for n in "${names[@]}"; do
  # shellcheck disable=SC2086
  ossid adapt scenes/adapt_dev.yaml --out "runs/dev/$n" ${RUNS[$n]} 2>"runs/dev/$n.err"
done
