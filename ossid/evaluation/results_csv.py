"""BOP results CSV files (``scene_id,im_id,obj_id,score,R,t,time``): rows, writing, reading."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.atomic import atomic_write_text

RESULTS_HEADER = "scene_id,im_id,obj_id,score,R,t,time"


@dataclass(frozen=True)
class ResultRow:
    """One row of a BOP results CSV: ``R`` (3, 3), ``t_mm`` (3,), ``time_s`` (-1 unknown)."""

    scene_id: int
    im_id: int
    obj_id: int
    score: float
    R: np.ndarray
    t_mm: np.ndarray
    time_s: float = -1.0


class ResultsFormatError(ValueError):
    """A results CSV is malformed; names the file and the (1-based) line."""

    def __init__(self, path, line: int | None, reason: str):
        self.path, self.line, self.reason = Path(path), line, reason
        where = f"{self.path}:{line}" if line is not None else str(self.path)
        super().__init__(f"{where}: {reason}")


def _floats(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in values)


def write_results_csv(path, rows: Iterable[ResultRow]) -> None:
    """Writes a BOP 2019 results CSV atomically (a temporary file renamed over ``path``)."""
    path = Path(path)
    lines = [RESULTS_HEADER]
    for k, r in enumerate(rows):
        R = np.asarray(r.R, dtype=np.float64).reshape(-1)
        t = np.asarray(r.t_mm, dtype=np.float64).reshape(-1)
        if R.size != 9 or t.size != 3 or not (np.isfinite(R).all() and np.isfinite(t).all()):
            raise ValueError(f"row {k}: R must be 9 and t 3 finite numbers, got {R}, {t}")
        lines.append(
            f"{int(r.scene_id)},{int(r.im_id)},{int(r.obj_id)},{float(r.score)!r},"
            f"{_floats(R)},{_floats(t)},{float(r.time_s)!r}"
        )
    atomic_write_text(path, "\n".join(lines) + "\n")


def _parse_row(path: Path, line_no: int, line: str, with_time: bool) -> ResultRow:
    fields = line.split(",")
    n = 7 if with_time else 6
    if len(fields) != n:
        raise ResultsFormatError(
            path, line_no, f"expected {n} comma-separated fields, got {line!r}"
        )
    names = ("scene_id", "im_id", "obj_id", "score", "R", "t", "time")
    parsed = []
    for k, (name, text) in enumerate(zip(names, fields)):
        try:
            if k < 3:
                parsed.append(int(text))
            elif name in ("R", "t"):
                parsed.append(np.array([float(v) for v in text.split()], dtype=np.float64))
            else:
                parsed.append(float(text))
        except ValueError as e:
            reason = f"bad {name} value {text.strip()!r} ({e})"
            raise ResultsFormatError(path, line_no, reason) from None
    *ids, score, R, t = parsed[:6]
    time_s = parsed[6] if with_time else -1.0
    if R.size != 9 or t.size != 3:
        raise ResultsFormatError(
            path, line_no, f"R needs 9 and t 3 space-separated values, got {R.size} and {t.size}"
        )
    if not (np.isfinite(R).all() and np.isfinite(t).all() and math.isfinite(score)):
        raise ResultsFormatError(path, line_no, "score, R and t must be finite")
    return ResultRow(*ids, score, R.reshape(3, 3), t, time_s)


def read_results_csv(path) -> list[ResultRow]:
    """Reads a BOP results CSV (header ``scene_id,im_id,obj_id,score,R,t,time``; the older
    header without ``time`` gives ``time_s = -1``). Blank lines are skipped."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: results file does not exist")
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    header = lines[0].strip().replace(" ", "") if lines else ""
    if header not in (RESULTS_HEADER, RESULTS_HEADER.rsplit(",", 1)[0]):
        raise ResultsFormatError(path, 1, f"header must be {RESULTS_HEADER!r}, got {header!r}")
    with_time = header == RESULTS_HEADER
    return [
        _parse_row(path, i + 1, line, with_time)
        for i, line in enumerate(lines)
        if i > 0 and line.strip()
    ]
