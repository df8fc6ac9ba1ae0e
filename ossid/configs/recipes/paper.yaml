# The paper's Algorithm 1 (ossid-paper.tex; r-pad/OSSID_code's defaults) on top of the OSSID
# recipe: pose in the region of the boxes scoring >= 0.5, a pose accepted on the scorer's
# calibrated confidence alone (no colour, support or carried labels, no object guard), a
# round every 32 labels of one epoch over all labels so far at lr 1e-4, the full frame at
# the estimator's own sampling (ZePHyR's).
base: ossid
name: paper
full_frame_sampling: equal
adapt:
  crop_score: 0.5
  accept_on: confidence
  threshold: null
  score_threshold: null
  appearance_threshold: null
  support_threshold: null
  propagate_frames: 0
  propagate_bars: true
  propagate_overlap: null
  propagate_icp_m: null
  round_samples: null
  lr: 1.0e-4
  min_object_labels: 0
