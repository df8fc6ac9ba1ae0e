#!/bin/bash
# issue 48, memory: glibc's mmap threshold fixed at 128 KiB (MALLOC_MMAP_THRESHOLD_, the same
# as mallopt(M_MMAP_THRESHOLD) at start: no dynamic threshold, large blocks returned on free)
# against the default, the two runs at once, one thread each (RSS, not time, is compared).
M=/work/main; PY=$M/.venv/bin/python; R=$M/runs/rss2
export PYOPENGL_PLATFORM=egl
mkdir -p $R; cd $M
$PY bench/long_stream.py --data runs/perf/dev5810_500 --threads 1 --out $R/default > $R/default.log 2>&1 &
MALLOC_MMAP_THRESHOLD_=131072 $PY bench/long_stream.py --data runs/perf/dev5810_500 --threads 1 --out $R/mmap128k > $R/mmap128k.log 2>&1 &
wait
echo done > $R/DONE
