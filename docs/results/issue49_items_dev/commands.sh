#!/bin/bash
# issue 49 dev experiments on dev5830 (library, 6 x 20), one after the other
cd /work/main
B=(--workers 2 seed=5830 streams=6 "scene_overrides=[scenes=1, frames=20]" "adapt_overrides=[snapshot_curve=false, adapt.oracle.pose=false, targets=library]" "differences=[ossid-baseline]")
.venv/bin/ossid experiment dev --out runs/lib_neg "${B[@]}" "variants=[baseline, ossid]" "factors=[{key: adapt.adapt.rounds.negatives, label: negatives, levels: [0, 1]}]" > runs/lib_neg.log 2>&1
.venv/bin/ossid experiment dev --out runs/lib_carryout "${B[@]}" "variants=[baseline, ossid]" "factors=[{key: adapt.adapt.carry.output, label: carry_output, levels: [false, true]}]" > runs/lib_carryout.log 2>&1
.venv/bin/ossid experiment dev --out runs/lib_icp "${B[@]}" "variants=[baseline, ossid]" "factors=[{key: adapt.icp, label: icp, levels: [false, true]}]" > runs/lib_icp.log 2>&1
