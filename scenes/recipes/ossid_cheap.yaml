# Cheap rounds (issue 48), a candidate against `ossid` on the development streams: each
# round's samples cut to 160-px windows around their labels (one whole frame a batch for the
# negatives), the stem and the stride-4 block frozen. Everything else is the `ossid` recipe.
base: ossid
name: ossid_cheap
adapt:
  rounds:
    window: 160
    full_frames: 1
    freeze_at: 2
