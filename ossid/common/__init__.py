"""Pieces every stage shares: masks (COCO RLE, tight boxes), content hashes, atomic writes."""

from ossid.common.hashing import model_digest, settings_key
from ossid.common.masks import rle, tight_box, unrle
from sim.atomic import atomic_path, atomic_torch_save, atomic_write_bytes, atomic_write_text
from sim.configlib import ConfigError

__all__ = [
    "ConfigError",
    "atomic_path",
    "atomic_torch_save",
    "atomic_write_bytes",
    "atomic_write_text",
    "model_digest",
    "rle",
    "settings_key",
    "tight_box",
    "unrle",
]
