# A development ablation of issue 48 (not shipped): each round's samples cut to 160-px
# windows around their labels (one whole frame a batch for the negatives), on the recipe's
# frozen stem and stride-4 block. On dev 5820-5825 (docs/results.md, "Cheap rounds"):
# -9.2 [-13.0, -5.8] mAP against the recipe then, -7.0 [-11.6, -1.7] for the windows alone.
base: ossid
name: ossid_cheap
adapt:
  rounds:
    window: 160
    full_frames: 1
