#!/bin/bash
# issue 48 second round: 3cfa839 (prev) against 882f16b (now), sequential, nothing else running.
set -x
M=/work/main; B=/work/prev; PY=$M/.venv/bin/python; R=$M/runs/m48b
export PYOPENGL_PLATFORM=egl
mkdir -p $R
(cd $B && PYTHONPATH=$B $PY -m pytest -q -p no:cacheprovider tests/test_pose_kernels.py) > $R/warm_prev.log 2>&1
# the hardware's ceiling: one finetune-step bench alone, then two at once
(cd $M && $PY bench/finetune_step.py --steps 10 --settings freeze_at=2) > $R/ceiling_alone.log 2>&1
(cd $M && $PY bench/finetune_step.py --steps 10 --settings freeze_at=2 > $R/ceiling_pair_a.log 2>&1 & $PY bench/finetune_step.py --steps 10 --settings freeze_at=2 > $R/ceiling_pair_b.log 2>&1; wait)
(cd $M && $PY bench/finetune_step.py --steps 10 --settings freeze_at=2,layout=nchw freeze_at=2) > $R/finetune_step.log 2>&1
(cd $B && PYTHONPATH=$B $PY bench/adapt_timing.py --data $M/runs/perf/dev5800 --max-frames 50 --finetune-every 32 --rows baseline,ossid_sync) > $R/timing_prev.log 2>&1
(cd $M && $PY bench/adapt_timing.py --data $M/runs/perf/dev5800 --max-frames 50 --finetune-every 32 --rows baseline,ossid_sync) > $R/timing_now.log 2>&1
for run in "prev 2 $B 2" "now 2 $M 2" "now 1 $M 2" "prev 2 $B 6" "now 2 $M 6"; do
  set -- $run
  name=ho_${1}_w$2_s$4
  date -u +%FT%TZ > $R/$name.start
  (cd $3 && PYTHONPATH=$3 /usr/bin/time -v $M/.venv/bin/ossid experiment heldout --out $R/$name --workers $2 seed=5820 streams=$4) > $R/$name.log 2>&1
  date -u +%FT%TZ > $R/$name.end
done
echo done > $R/ALL_DONE
