# Issue 49, item 2: the presence stage on the development streams 5830-5835 (library setting,
# 6 single-scene streams x 20 frames, 21 queries a frame), 2026-12-25, this project's 2-core VM.
# The cell presence_after=None ran first (3 streams, then 6; the stage did not exist or was
# off: the same records), the cells 3 and 6 at de86eb2. Every variant's pose_det_units were
# filled in afterwards by backfill_pose_det_units.py (the same evaluation; it asserts the
# stored 6D AP is reproduced), and the command rerun to aggregate (the streams-pooled tables).
ossid experiment dev --out runs/lib_dev0 --workers 2 seed=5830 streams=6 \
  "scene_overrides=[scenes=1, frames=20]" \
  "adapt_overrides=[snapshot_curve=false, adapt.oracle.pose=false, targets=library]" \
  "variants=[baseline, ossid]" "differences=[ossid-baseline]" \
  "factors=[{key: adapt.adapt.presence.after, label: presence_after, levels: [null, 3, 6]}]"
# paired, the stage on (cell 1) against off (cell 0), OSSID only:
for m in det_map50 pose_ar pose_det_ap label_precision inference_ms_per_frame; do
  ossid analyze paired --variant ossid --metric $m runs/lib_dev0/results.json:1 runs/lib_dev0/results.json:0
done
# the signals of presence (AUC shown against absent), on the cell with the stage off:
python docs/results/issue49_presence_dev/signals.py runs/lib_dev0
