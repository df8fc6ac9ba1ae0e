#!/bin/bash
# fresh set 19 (14300-14305; docs/heldout.yaml, registered at f9facc2 before it ran), at f9facc2
ossid experiment table1 --out runs/set19_table1 --workers 2 seed=14300
ossid experiment heldout --out runs/set19_inventory --workers 2 seed=14300 "adapt_overrides=[snapshot_curve=false, adapt.oracle.pose=false, targets=inventory]" "variants=[ossid]" "differences=[]"
# per-stream rows, stage times, regions, library / inventory (report.log)
python docs/results/set19_table1/report.py runs/set19_table1 runs/set19_inventory
# labels and presence decisions (presence.log, presence_decisions.log): ossid analyze presence RECORDS DATA ... per regime
# the same pose search in the ground-truth visible box (a hint), the ycbv_novel streams (gt_box.log)
for d in runs/set19_table1/data/ycbv_novel-*; do n=$(basename $d)
  ossid estimate-poses --data $d --region gt-box --out runs/set19_gtbox/$n.csv
  ossid eval-pose --data $d --results runs/set19_gtbox/$n.csv --out runs/set19_gtbox/$n.json
done
# the same on the LM-O-like streams (gt_box.log)
for d in runs/set19_table1/data/lmo_like-*; do n=$(basename $d)
  ossid estimate-poses --data $d --region gt-box --out runs/set19_gtbox/$n.csv
  ossid eval-pose --data $d --results runs/set19_gtbox/$n.csv --out runs/set19_gtbox/$n.json
done
# a reference, after the judgment: the full frame on every frame of the YCB-V-like streams
ossid experiment table1 --out runs/set19_zephyr_all --workers 2 seed=14300 "adapt_overrides=[snapshot_curve=false, adapt.oracle.pose=false, targets=library, full_frame_sampling=equal, zephyr_every=1]" "variants=[zephyr]" "differences=[]" "ratios=[]" "factors=[{key: scene, label: regime, levels: [ycbv_novel]}]"
