"""Analyses of finished experiments and runs (``ossid analyze``): the gap share and label
precision of an experiment's results, paired differences over streams, the label funnel of
a run's records, presence errors of a run without a target list, the domain gap between
two cells (:mod:`ossid.analysis.shift`); on the project's one bootstrap (:mod:`ossid.common.bootstrap`)."""

from ossid.analysis.funnel import (
    TargetRow,
    bar_grid,
    best_iou,
    check_record_pairs,
    funnel,
    target_rows,
)
from ossid.analysis.gap_share import (
    GapShare,
    LabelSummary,
    cell_gap_shares,
    cell_headline,
    gap_share,
    label_summary,
    merge_oracle,
    pooled,
)
from ossid.analysis.paired import (
    PairDifference,
    PooledDifference,
    pair_differences,
    paired_cells,
    per_seed,
    pooled_difference,
)
from ossid.analysis.presence import PRESENCE, QueryRow, presence_table, query_rows
from ossid.analysis.shift import (
    ShiftFigures,
    level_strength,
    plot_shift,
    shift_figures,
    shift_rows,
)

__all__ = [
    "PRESENCE",
    "QueryRow",
    "presence_table",
    "query_rows",
    "ShiftFigures",
    "level_strength",
    "plot_shift",
    "shift_figures",
    "shift_rows",
    "GapShare",
    "LabelSummary",
    "PairDifference",
    "PooledDifference",
    "TargetRow",
    "bar_grid",
    "best_iou",
    "cell_gap_shares",
    "cell_headline",
    "check_record_pairs",
    "funnel",
    "gap_share",
    "label_summary",
    "merge_oracle",
    "pair_differences",
    "paired_cells",
    "per_seed",
    "pooled",
    "pooled_difference",
    "target_rows",
]
