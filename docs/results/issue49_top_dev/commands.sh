#!/bin/bash
# issue 49 dev, item 3 and the presence stage's exploration, on dev5830 (library, 6 x 20),
# one after the other; each folder a copy of runs/lib_carryout (its cached level-off runs)
B=(--workers 2 seed=5830 streams=6 "scene_overrides=[scenes=1, frames=20]" "adapt_overrides=[snapshot_curve=false, adapt.oracle.pose=false, targets=library]" "differences=[ossid-baseline]")
ossid experiment dev --out runs/lib_explore "${B[@]}" "variants=[baseline, ossid]" "factors=[{key: adapt.adapt.presence.explore_region, label: explore_region, levels: [region, top]}]"
ossid experiment dev --out runs/lib_trust "${B[@]}" "variants=[baseline, ossid]" "factors=[{key: adapt.adapt.crop.trust, label: trust, levels: [null, 2]}]"
ossid experiment dev --out runs/lib_backoff "${B[@]}" "variants=[baseline, ossid]" "factors=[{key: adapt.adapt.presence.explore_backoff, label: explore_backoff, levels: [1.0, 2.0]}]"
# carry.output on top of the back-off (the two adopted together)
B2=(--workers 2 seed=5830 streams=6 "scene_overrides=[scenes=1, frames=20]" "adapt_overrides=[snapshot_curve=false, adapt.oracle.pose=false, targets=library, adapt.presence.explore_backoff=2.0]" "differences=[ossid-baseline]")
ossid experiment dev --out runs/lib_combo "${B2[@]}" "variants=[baseline, ossid]" "factors=[{key: adapt.adapt.carry.output, label: carry_output, levels: [false, true]}]"
# paired, OSSID, level 1 against level 0, for each folder X and metric M
for X in explore trust backoff combo; do for M in inference_ms_per_frame pose_ms_per_frame pose_ar pose_det_ap det_map50 label_precision labels skipped skipped_shown; do
  echo "== $M"; ossid analyze paired --variant ossid --metric $M runs/lib_$X/results.json:1 runs/lib_$X/results.json:0 | grep pooled
done > ${X}_paired.log; done
