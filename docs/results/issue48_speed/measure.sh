#!/bin/bash
# issue 48 before/after measurements, sequential, nothing else running.
set -x
M=/work/main; B=/work/before; PY=$M/.venv/bin/python; R=$M/runs/m48
export PYOPENGL_PLATFORM=egl
mkdir -p $R
cd $M
[ -d runs/perf/dev5800 ] || $M/.venv/bin/ossid generate ycbv_novel --out runs/perf/dev5800 --scenes 1 --frames 50 --seed 5800 > $R/gen.log 2>&1
(cd $B && PYTHONPATH=$B $PY -m pytest -q -p no:cacheprovider tests/test_pose_kernels.py) > $R/warm_before.log 2>&1
date -u +%FT%TZ > $R/t_timing_before
(cd $B && PYTHONPATH=$B $PY bench/adapt_timing.py --data $M/runs/perf/dev5800 --max-frames 50 --finetune-every 32 --rows baseline,ossid_sync) > $R/timing_before.log 2>&1
(cd $M && $PY bench/adapt_timing.py --data $M/runs/perf/dev5800 --max-frames 50 --finetune-every 32 --rows baseline,ossid_sync) > $R/timing_after.log 2>&1
(cd $B && PYTHONPATH=$B $PY bench/profile_ossid.py --data $M/runs/perf/dev5800 --max-frames 50 --out $R/prof_before) > $R/prof_before.log 2>&1
(cd $M && $PY bench/profile_ossid.py --data $M/runs/perf/dev5800 --max-frames 50 --out $R/prof_after) > $R/prof_after.log 2>&1
(cd $M && $PY bench/finetune_step.py --steps 6 --settings full freeze_at=2) > $R/finetune_step.log 2>&1
for run in "before 2 $B" "after 2 $M" "after 1 $M"; do
  set -- $run
  name=ho_${1}_w$2
  date -u +%FT%TZ > $R/$name.start
  (cd $3 && PYTHONPATH=$3 /usr/bin/time -v $M/.venv/bin/ossid experiment heldout --out $R/$name --workers $2 seed=5820 streams=2) > $R/$name.log 2>&1
  date -u +%FT%TZ > $R/$name.end
done
echo done > $R/ALL_DONE
