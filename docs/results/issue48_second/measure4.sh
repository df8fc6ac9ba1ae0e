#!/bin/bash
# issue 48: 1 worker against 2 again, the VM's ceiling beside it (the VM ran slow until ~09:35)
set -x
M=/work/main; PY=$M/.venv/bin/python; R=$M/runs/m48b
export PYOPENGL_PLATFORM=egl
cd $M
$PY docs/results/issue48_speed/ceiling.py > $R/ceiling_loops_a.json 2>&1
$PY bench/finetune_step.py --threads 1 --steps 10 --settings freeze_at=2 > $R/ceil2_alone.log 2>&1
($PY bench/finetune_step.py --threads 1 --steps 10 --settings freeze_at=2 > $R/ceil2_pair_a.log 2>&1 & $PY bench/finetune_step.py --threads 1 --steps 10 --settings freeze_at=2 > $R/ceil2_pair_b.log 2>&1; wait)
for w in 2 1; do
  name=ho_now_w${w}_s2_again
  date -u +%FT%TZ > $R/$name.start
  /usr/bin/time -v $M/.venv/bin/ossid experiment heldout --out $R/$name --workers $w seed=5820 streams=2 > $R/$name.log 2>&1
  date -u +%FT%TZ > $R/$name.end
done
$PY docs/results/issue48_speed/ceiling.py > $R/ceiling_loops_b.json 2>&1
echo done > $R/M4_DONE
