# The paper's Algorithm 1 (ossid-paper.tex; r-pad/OSSID_code's defaults) on top of the OSSID
# recipe: pose in the region of the boxes scoring >= 0.5 (no top-box cascade), a pose accepted on the scorer's
# calibrated confidence alone (no colour, support or carried labels, no frame resolver, no
# object guard), a
# round every 32 labels of one epoch over all labels so far at lr 1e-4, the full frame at
# the estimator's own sampling (ZePHyR's).
base: ossid
name: paper
full_frame_sampling: equal
adapt:
  crop:
    score: 0.5
    cascade: false
  accept:
    quantity: confidence
    threshold: null
    score_threshold: null
    colour: null
    support: null
  carry:
    frames: 0
    filters: true
    icp_m: null
  resolve:
    overlap: null
    own: null
  rounds:
    samples: null
    lr: 1.0e-4
    freeze_at: 0   # every weight trains, as in the authors' finetuning
  policy:
    min_object_labels: 0
