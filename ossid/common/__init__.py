"""Pieces every stage shares: masks (COCO RLE, tight boxes), content hashes, atomic writes."""

from ossid.common.hashing import dataset_digest, file_digest, model_digest, settings_key
from ossid.common.masks import rle, tight_box, unrle
from ossid.common.numerics import TINY_WEIGHT, flush_tiny_weights
from sim.atomic import atomic_path, atomic_torch_save, atomic_write_bytes, atomic_write_text
from sim.configlib import ConfigError

__all__ = [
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
