"""Zero-shot pose estimation: regions and OSSID's crop, object data, PPF and SIFT hypotheses,
the learned scorer, confidence, the estimator, its cache, the dataset runner, scorer pretraining
and calibration."""

from ossid.pose.cache import PoseCache, region_key
from ossid.pose.calibrate import (
    ERROR_FIELDS,
    calibration_records,
    choose_threshold,
    plot_calibration,
    write_threshold,
)
from ossid.pose.confidence import ConfidenceConfig, DepthAgreement, depth_agreement, pose_confidence
from ossid.pose.estimate_poses import (
    distinct_top,
    estimate_dataset,
    region_detector,
    summarise_times,
)
from ossid.pose.estimator import (
    EstimateResult,
    LoadedScorer,
    PoseConfig,
    PoseEstimator,
    icp_refine,
    load_scorer,
)
from ossid.pose.features import FrameContext, depth_normals
from ossid.pose.hypotheses import (
    Hypotheses,
    HypothesisConfig,
    appearance_hypotheses,
    free_space_violation,
    generate_hypotheses,
    geometric_hypotheses,
    model_ppf,
    template_sift,
)
from ossid.pose.objects import ObjectCache, PoseObject, make_pose_object, sample_surface
from ossid.pose.ppf import PPFModel, build_model, cluster_poses, rot_x, vote
from ossid.pose.pretrain_scorer import (
    ScorerTrainConfig,
    collect_targets,
    load_targets,
    save_scorer,
    save_targets,
    score_sets,
    top1_metrics,
    train_scorer,
)
from ossid.pose.region import REGION_MODES, Region, enlarge, ossid_crop, region_box, xywh_to_xyxy
from ossid.pose.scorer import N_FEATURES, PointScorer, add_error, point_features, zephyr_loss

__all__ = [
    "ConfidenceConfig",
    "DepthAgreement",
    "ERROR_FIELDS",
    "EstimateResult",
    "FrameContext",
    "Hypotheses",
    "HypothesisConfig",
    "LoadedScorer",
    "N_FEATURES",
    "ObjectCache",
    "PPFModel",
    "PointScorer",
    "PoseCache",
    "PoseConfig",
    "PoseEstimator",
    "PoseObject",
    "REGION_MODES",
    "Region",
    "ScorerTrainConfig",
    "add_error",
    "appearance_hypotheses",
    "build_model",
    "calibration_records",
    "choose_threshold",
    "cluster_poses",
    "collect_targets",
    "depth_agreement",
    "depth_normals",
    "distinct_top",
    "enlarge",
    "estimate_dataset",
    "free_space_violation",
    "generate_hypotheses",
    "geometric_hypotheses",
    "icp_refine",
    "load_scorer",
    "load_targets",
    "make_pose_object",
    "model_ppf",
    "ossid_crop",
    "plot_calibration",
    "point_features",
    "pose_confidence",
    "region_box",
    "region_detector",
    "region_key",
    "rot_x",
    "sample_surface",
    "save_scorer",
    "save_targets",
    "score_sets",
    "summarise_times",
    "template_sift",
    "top1_metrics",
    "train_scorer",
    "vote",
    "write_threshold",
    "xywh_to_xyxy",
    "zephyr_loss",
]
