#!/bin/bash
# Generation with an empty asset cache ($OSSID_SIM_CACHE), the code of REV against this
# checkout, one after the other on this machine, and whether their datasets are the same
# bytes. A fresh clone's first `make demo` pays this cost.
#   bash bench/cold_generate.sh REV [SCENES] [FRAMES] [SEED]
# Prints a line per side and a JSON line last.
set -euo pipefail
rev=${1:?usage: bench/cold_generate.sh REV [SCENES] [FRAMES] [SEED]}
scenes=${2:-2}; frames=${3:-3}; seed=${4:-4243}
here=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
trap 'git -C "$here" worktree remove --force "$tmp/before_tree" >/dev/null 2>&1 || true; rm -rf "$tmp"' EXIT
git -C "$here" worktree add -q "$tmp/before_tree" "$rev"
export PYOPENGL_PLATFORM=${PYOPENGL_PLATFORM:-egl}
py="$here/.venv/bin/python"
declare -A secs
for side in before after; do
  if [ "$side" = before ]; then dir=$tmp/before_tree; else dir=$here; fi
  mkdir -p "$tmp/cache_$side"
  # the scene config: a revision before the shipped configs (issue 36) names the file
  if [ -f "$dir/scenes/ycbv_novel.yaml" ]; then scene=scenes/ycbv_novel.yaml; else scene=ycbv_novel; fi
  s=$(date +%s.%N)
  (cd "$dir" && OSSID_SIM_CACHE=$tmp/cache_$side PYTHONPATH=$dir "$py" -c "import sys; from ossid.cli import main; sys.exit(main(sys.argv[1:]))" \
    generate "$scene" --out "$tmp/data_$side" --scenes "$scenes" --frames "$frames" --seed "$seed" > /dev/null 2>&1)
  e=$(date +%s.%N)
  secs[$side]=$(echo "$e - $s" | bc)
  echo "$side ($([ "$side" = before ] && echo "$rev" || echo checkout)): ${secs[$side]} s, $(ls "$tmp/cache_$side/assets" | wc -l) cache entries"
done
same=false; diff -r "$tmp/data_before" "$tmp/data_after" > /dev/null && same=true
echo "{\"rev\": \"$rev\", \"scenes\": $scenes, \"frames\": $frames, \"before_s\": ${secs[before]}, \"after_s\": ${secs[after]}, \"same_bytes\": $same, \"machine\": \"$(hostname)\"}"
