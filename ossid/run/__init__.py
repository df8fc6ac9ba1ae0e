"""One dataset's run (``ossid adapt`` / ``ossid evaluate``): its config (:class:`RunConfig`,
a recipe), each variant's loop (:func:`adapt_variant`, giving a :class:`VariantRun`) and its
outputs, the scoring against ground truth (metrics, the detection units and their intervals
over scenes, the snapshots' progress curve), the report (the paper's Table I layout) and the
later scoring of a run made without ground truth (:func:`evaluate_run`)."""

from ossid.run.config import (
    RunConfig,
    VariantRun,
)
from ossid.run.metrics import (
    detection_metrics,
    label_precision,
    pose_error_vs_score,
    presence_decisions,
    timing,
)
from ossid.run.report import (
    qualitative_panels,
    table_md,
    table_unscored,
)
from ossid.run.rescore import (
    evaluate_run,
)
from ossid.run.runner import (
    adapt_variant,
    calibrated_thresholds,
    check_inputs,
    loop_finetuner,
    loop_pose,
    output_rows,
    pretrained_detector,
    run_experiment,
    snapshot_writer,
    variant_adapt_settings,
    variant_key,
    variant_stream,
    write_variant_outputs,
)
from ossid.run.scoring import (
    GT_VARIANTS,
    PAIRS,
    evaluate_variant,
    has_ground_truth,
    run_intervals,
    run_summary,
    variant_line,
    write_report,
)
from ossid.run.snapshots import (
    load_snapshot,
    snapshot_curve,
    snapshot_files,
    snapshot_metrics,
)
from ossid.run.units import (
    DetectionUnits,
    bench_intervals,
    detection_units,
    scene_draws,
    unit_aps,
    weighted_map,
)

__all__ = [
    "DetectionUnits",
    "GT_VARIANTS",
    "PAIRS",
    "RunConfig",
    "VariantRun",
    "adapt_variant",
    "bench_intervals",
    "calibrated_thresholds",
    "check_inputs",
    "detection_metrics",
    "detection_units",
    "evaluate_run",
    "evaluate_variant",
    "has_ground_truth",
    "label_precision",
    "load_snapshot",
    "loop_finetuner",
    "loop_pose",
    "pose_error_vs_score",
    "presence_decisions",
    "pretrained_detector",
    "qualitative_panels",
    "run_experiment",
    "run_intervals",
    "run_summary",
    "scene_draws",
    "snapshot_curve",
    "snapshot_files",
    "snapshot_metrics",
    "snapshot_writer",
    "table_md",
    "table_unscored",
    "timing",
    "unit_aps",
    "variant_adapt_settings",
    "variant_key",
    "variant_stream",
    "variant_line",
    "weighted_map",
    "write_report",
    "output_rows",
    "write_variant_outputs",
]
