#!/bin/bash
# issue 39 item 4, as it ran (2026-12-24, commit d781648's code, 1 worker, domain_gap on the other core):
# the scorer's bars calibrated on pretrain-object scenes rendered by the rasteriser and by Cycles
# (the same 5 scenes x 6 frames, the shipped calibration's seed 2600), each checked on the other.
O=runs/calib_cycles
GEN="ycbv_novel --scenes 5 --frames 6 --seed 2600 objects.split=pretrain[0::2] distractors.split=pretrain[1::2] distractors.count=[0,2]"
ossid generate $GEN --out $O/pyr --workers 1
ossid generate $GEN --out $O/cyc --workers 1 render.backend=blenderproc render.samples=4 render.denoiser=intel
cp weights/scorer_pretrain.pt $O/scorer_copy.pt   # calibrate-scorer stores its bars in --scorer
CAL="--split test --max-targets 200 --region detector --detector weights/detector_pretrain.pt --correct translation --min-precision 0.95 --scorer $O/scorer_copy.pt"
ossid calibrate-scorer --data $O/pyr $CAL --check-data $O/cyc --records $O/rec_pyr.json --check-records $O/rec_cyc.json
ossid calibrate-scorer --data $O/cyc $CAL --check-data $O/pyr --records $O/rec_cyc.json --check-records $O/rec_pyr.json --plot $O/calib_cyc.png
# (the first calibrate-scorer ran without --scorer and stored its bars in the worktree's shipped
# weights; they were restored from git at 07:03; the network weights were never changed)
