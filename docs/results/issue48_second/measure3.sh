#!/bin/bash
# issue 48 follow-ups: the VM's 2-process ceiling, interleaved one-stream timings, and RSS with
# glibc's mmap threshold fixed. Sequential, nothing else running.
set -x
M=/work/main; B=/work/prev; PY=$M/.venv/bin/python; R=$M/runs/m48b
export PYOPENGL_PLATFORM=egl
cd $M
# ceiling: one single-threaded finetune-step bench alone, then two at once
$PY bench/finetune_step.py --threads 1 --steps 10 --settings freeze_at=2 > $R/ceil1_alone.log 2>&1
($PY bench/finetune_step.py --threads 1 --steps 10 --settings freeze_at=2 > $R/ceil1_pair_a.log 2>&1 & $PY bench/finetune_step.py --threads 1 --steps 10 --settings freeze_at=2 > $R/ceil1_pair_b.log 2>&1; wait)
# one stream, prev and now interleaved twice more
for i in 2 3; do
  (cd $B && PYTHONPATH=$B $PY bench/adapt_timing.py --data $M/runs/perf/dev5800 --max-frames 50 --finetune-every 32 --rows baseline,ossid_sync) > $R/timing_prev$i.log 2>&1
  (cd $M && $PY bench/adapt_timing.py --data $M/runs/perf/dev5800 --max-frames 50 --finetune-every 32 --rows baseline,ossid_sync) > $R/timing_now$i.log 2>&1
done
echo done > $R/M3_DONE
