# The paper's Table I in its real form (issue 49, item 5), per regime (the YCB-V-like
# streams, ycbv_novel, and the LM-O-like ones, lmo_like), in BOP 2024's `library` setting
# (every model of the dataset queried in every frame; nothing says which are there):
#   baseline  the pretrained detector, the pose searched in its crop
#   zephyr    the full frame, at the crop's (equal) sampling: ZePHyR's whole-image search
#   ossid     the shipped recipe, adapting online on the stream
#   oracle    the detector finetuned on ground-truth labels (its detection only)
# Columns (results.md, "The variants side by side"): detection AP@0.5 with false positives,
# 6D AP (BOP 2024), pose AR, labels and their precision (labels on absent objects wrong),
# inference ms a frame (detector + pose, the paper's definition), training ms a frame.
# The full frame at equal sampling costs 5-9 s a frame here (YCB-V-like, 21 queries) and
# 9-12 s (LM-O-like, 8), against 2-5 s for the crop pipelines (set 19, 2 workers): it
# learns nothing, so it runs and is scored on every 10th frame only (zephyr_every: frames
# 0, 10, 20, 30, 40 of each stream, a uniform subsample; its rows say how many frames).
# Tune on dev seeds (the default, 5840..); judge on a fresh set registered first in
# docs/heldout.yaml. Run: ossid experiment table1 --out runs/table1_setN --workers 2 seed=S
name: table1
description: >-
  Table I per regime in the library setting: the pretrained detector with the pose in its
  crop, the full frame at equal sampling, OSSID and the oracle; detection and 6D AP with
  false positives, pose AR, labels and their precision, inference and training time.
scene_overrides: [scenes=1, frames=50]
adapt_overrides:
  - snapshot_curve=false
  - adapt.oracle.pose=false
  - targets=library
  - full_frame_sampling=equal
  - zephyr_every=10
variants: [baseline, zephyr, ossid, oracle]
differences: [ossid-baseline, ossid-zephyr, oracle-baseline, ossid-oracle]
ratios: [ossid/baseline, zephyr/ossid, zephyr/baseline]
factors:
  - key: scene
    label: regime
    levels: [ycbv_novel, lmo_like]
streams: 6
seed: 5840
