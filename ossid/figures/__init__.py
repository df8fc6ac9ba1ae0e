"""The harness's figures, drawn with the project's one pyplot and save helper
(:mod:`ossid.common.plotting`): one run's (mAP against images seen, pose error against score,
the time breakdown, the qualitative grid), an experiment's (each metric against its factor's
levels), the online learning curve and one frame before and after adaptation."""

from ossid.figures.before_after import (
    IOU_CORRECT,
    BeforeAfter,
    FrameBox,
    display_name,
    experiment_before_after,
    frame_boxes,
    plot_before_after,
)
from ossid.figures.experiment_figures import (
    plot_metric,
)
from ossid.figures.learning_curve import (
    LINE_STYLES,
    MARKERS,
    LearningCurve,
    VariantCurve,
    experiment_learning_curve,
    experiment_runs,
    frame_grid,
    frame_order,
    online_map,
    plot_learning_curve,
    read_records,
    runs_learning_curve,
    stream_band,
    stream_data,
    target_results,
)
from ossid.figures.run_figures import (
    map_vs_images,
    qualitative_grid,
    score_vs_error,
    time_breakdown,
)

__all__ = [
    "BeforeAfter",
    "FrameBox",
    "IOU_CORRECT",
    "LINE_STYLES",
    "LearningCurve",
    "MARKERS",
    "VariantCurve",
    "display_name",
    "experiment_before_after",
    "experiment_learning_curve",
    "experiment_runs",
    "frame_boxes",
    "frame_grid",
    "frame_order",
    "map_vs_images",
    "online_map",
    "plot_before_after",
    "plot_learning_curve",
    "plot_metric",
    "qualitative_grid",
    "read_records",
    "runs_learning_curve",
    "score_vs_error",
    "stream_band",
    "stream_data",
    "target_results",
    "time_breakdown",
]
