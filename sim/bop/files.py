"""File access shared by the BOP readers: the dataset error classes and checked reads of
JSON values, numbers and images, each failure naming the file (and the field)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np


class BopFormatError(ValueError):
    """A BOP dataset file or folder is missing or malformed; ``path`` names it."""

    def __init__(self, path: Path | str, reason: str):
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


class BopMissingFileError(BopFormatError, FileNotFoundError):
    """A required BOP file or folder does not exist."""

    def __init__(self, path: Path | str, reason: str = "does not exist"):
        BopFormatError.__init__(self, path, reason)


def load_json(path: Path):
    if not path.is_file():
        raise BopMissingFileError(path)
    try:
        with open(path, "rb") as f:
            return json.load(f)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise BopFormatError(path, f"invalid JSON ({e})") from e


def finite_numbers(path: Path, where: str, value, n: int) -> np.ndarray:
    """``value`` as ``n`` finite float64 numbers, or a BopFormatError naming file and field."""
    try:
        a = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError) as e:
        raise BopFormatError(path, f"{where}: expected {n} numbers ({e})") from e
    if a.size != n:
        raise BopFormatError(path, f"{where}: expected {n} numbers, got {a.size}")
    if not np.isfinite(a).all():
        raise BopFormatError(path, f"{where}: not finite ({a.tolist()})")
    return a


def positive_number(path: Path, where: str, value) -> float:
    """``value`` as a finite positive float, or a BopFormatError naming file and field."""
    try:
        v = float(value)
    except (TypeError, ValueError) as e:
        raise BopFormatError(path, f"{where}: expected a number ({e})") from e
    if not (math.isfinite(v) and v > 0):
        raise BopFormatError(path, f"{where}: must be a positive number, got {value!r}")
    return v


def int_keyed(path: Path, data) -> dict:
    if not isinstance(data, dict):
        raise BopFormatError(path, f"expected a JSON object, got {type(data).__name__}")
    try:
        return {int(k): v for k, v in data.items()}
    except ValueError as e:
        raise BopFormatError(path, f"keys must be integer ids ({e})") from e


def find_image(folder: Path, im_id: int, exts: tuple[str, ...]) -> Path:
    stem = f"{im_id:06d}"
    for ext in exts:
        p = folder / f"{stem}{ext}"
        if p.is_file():
            return p
    raise BopMissingFileError(
        folder / f"{stem}{exts[0]}", f"does not exist (tried {', '.join(exts)})"
    )


def imread(path: Path, flags: int) -> np.ndarray:
    im = cv2.imread(str(path), flags)
    if im is None:
        raise BopFormatError(path, "cannot be decoded as an image")
    return im
