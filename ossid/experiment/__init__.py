"""The experiment harness (``ossid adapt``): config, variant runner, metrics, intervals,
snapshots, report."""

from ossid.experiment.config import ExperimentConfig
from ossid.experiment.intervals import (
    DetectionUnits,
    bench_intervals,
    detection_units,
    scene_draws,
    weighted_map,
)
from ossid.experiment.metrics import detection_metrics, label_precision, pose_error_vs_score, timing
from ossid.experiment.report import (
    map_vs_images,
    qualitative_grid,
    qualitative_panels,
    score_vs_error,
    table_md,
    table_unscored,
    time_breakdown,
)
from ossid.experiment.rescore import evaluate_run
from ossid.experiment.runner import (
    calibrated_thresholds,
    check_inputs,
    run_experiment,
    run_variant,
    variant_key,
    write_variant_outputs,
)
from ossid.experiment.scoring import (
    GT_VARIANTS,
    PAIRS,
    evaluate_variant,
    has_ground_truth,
    run_intervals,
    run_summary,
    variant_line,
    write_report,
)
from ossid.experiment.snapshots import (
    load_snapshot,
    snapshot_curve,
    snapshot_files,
    snapshot_metrics,
)

__all__ = [
    "GT_VARIANTS",
    "PAIRS",
    "DetectionUnits",
    "ExperimentConfig",
    "bench_intervals",
    "calibrated_thresholds",
    "check_inputs",
    "detection_units",
    "detection_metrics",
    "evaluate_run",
    "evaluate_variant",
    "has_ground_truth",
    "label_precision",
    "load_snapshot",
    "map_vs_images",
    "pose_error_vs_score",
    "qualitative_grid",
    "qualitative_panels",
    "run_experiment",
    "run_intervals",
    "run_summary",
    "run_variant",
    "scene_draws",
    "score_vs_error",
    "snapshot_curve",
    "snapshot_files",
    "snapshot_metrics",
    "table_md",
    "table_unscored",
    "time_breakdown",
    "timing",
    "variant_key",
    "variant_line",
    "write_report",
    "weighted_map",
    "write_variant_outputs",
]
