"""Pieces every stage shares: masks (COCO RLE, tight boxes), content hashes, atomic writes, the
project's one bootstrap (:mod:`ossid.common.bootstrap`) and its one way to draw and save a
figure (:mod:`ossid.common.plotting`), its thread pools pinned together
(:mod:`ossid.common.threads`)."""

from ossid.common.bootstrap import (
    N_BOOT,
    N_BOOT_ANALYSIS,
    Interval,
    bootstrap,
    draw_indices,
    finite,
    interval_of_mean,
    mean_ci,
    percentile_ci,
    ratio_of_differences,
)
from ossid.common.hashing import dataset_digest, file_digest, model_digest, settings_key
from ossid.common.masks import rle, tight_box, unrle
from ossid.common.numerics import TINY_WEIGHT, flush_tiny_weights
from ossid.common.plotting import pyplot, save_figure
from ossid.common.threads import children_at, restore_threads, set_threads, thread_counts
from sim.atomic import atomic_path, atomic_torch_save, atomic_write_bytes, atomic_write_text
from sim.configlib import ConfigError

__all__ = [
    "Interval",
    "N_BOOT",
    "N_BOOT_ANALYSIS",
    "bootstrap",
    "draw_indices",
    "finite",
    "interval_of_mean",
    "mean_ci",
    "percentile_ci",
    "pyplot",
    "ratio_of_differences",
    "save_figure",
    "children_at",
    "restore_threads",
    "set_threads",
    "thread_counts",
    "ConfigError",
    "TINY_WEIGHT",
    "atomic_path",
    "atomic_torch_save",
    "atomic_write_bytes",
    "atomic_write_text",
    "dataset_digest",
    "file_digest",
    "flush_tiny_weights",
    "model_digest",
    "rle",
    "settings_key",
    "tight_box",
    "unrle",
]
