"""The online learning curve of an experiment: detection mAP@0.5 against frames seen.

For each variant and each stream, the *online* mAP@0.5 over the first ``n`` frames of the
stream: the records of frames 1..n (each target's top-1 box as the loop recorded it, before
any finetune that included its frame), scored with the project's mAP
(:func:`ossid.evaluation.mean_ap`, the matching of
:func:`ossid.run.detection_metrics`), for ``n`` on a grid. Per variant, the
mean over the streams and its 95% bootstrap interval over the streams
(:func:`ossid.common.interval_of_mean`, the project's one bootstrap), drawn as a line with
its shaded band (the paper's figure of mAP against images seen).

This is evaluation: the ground truth is read here, after the runs, and nowhere else.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ossid.common.bootstrap import N_BOOT, interval_of_mean
from ossid.common.plotting import pyplot, save_figure
from ossid.evaluation import TargetResult, box_iou, gt_boxes_masks, mean_ap
from ossid.online import GroundTruthStore

# the learning curve's marker and dash of the k-th variant
MARKERS = ("o", "s", "^", "D", "v", "P")
LINE_STYLES = ("-", "--", "-.", ":")


@dataclass(frozen=True)
class VariantCurve:
    """One variant's curve on the grid of :class:`LearningCurve` (G points, S streams), all
    in percent: ``per_stream`` (S, G) each stream's online mAP@0.5 (NaN where undefined: a
    prefix with no scorable target, or ``n`` past the stream's end), ``mean`` (G,) the mean
    over the streams defined there, ``lo`` and ``hi`` (G,) its 95% bootstrap interval over
    those streams (NaN where no stream is defined)."""

    variant: str
    per_stream: np.ndarray
    mean: np.ndarray
    lo: np.ndarray
    hi: np.ndarray


@dataclass(frozen=True)
class LearningCurve:
    """Online mAP@0.5 against frames seen: ``frames`` (G,) int, the grid of ``n`` (frames
    seen, 1-based, increasing); ``curves`` one :class:`VariantCurve` per variant, in the
    experiment's order; ``streams`` S; ``n_boot`` the bootstrap draws of every band."""

    frames: np.ndarray
    curves: tuple[VariantCurve, ...]
    streams: int
    n_boot: int

    def curve(self, variant: str) -> VariantCurve:
        """The curve of ``variant`` (KeyError when the experiment has none)."""
        for c in self.curves:
            if c.variant == variant:
                return c
        raise KeyError(variant)

    def to_dict(self) -> dict:
        """JSON-ready: ``frames``, and per variant ``mean``, ``lo``, ``hi`` (G,) and
        ``per_stream`` (S, G), NaN as None."""

        def lst(a: np.ndarray) -> list:
            return [None if not np.isfinite(x) else float(x) for x in np.ravel(a)]

        return {
            "frames": self.frames.tolist(),
            "streams": self.streams,
            "n_boot": self.n_boot,
            "variants": {
                c.variant: {
                    "mean": lst(c.mean),
                    "lo": lst(c.lo),
                    "hi": lst(c.hi),
                    "per_stream": [lst(row) for row in c.per_stream],
                }
                for c in self.curves
            },
        }


def frame_grid(n_frames: int, every: int = 1) -> np.ndarray:
    """(G,) int: frames seen 1, 1 + every, ... and always ``n_frames`` itself (the whole
    stream); empty when ``n_frames`` is 0."""
    if every < 1:
        raise ValueError(f"every={every}: must be >= 1")
    if n_frames < 1:
        return np.zeros(0, int)
    grid = list(range(1, n_frames + 1, every))
    if grid[-1] != n_frames:
        grid.append(n_frames)
    return np.asarray(grid, int)


def frame_order(records: Sequence[Mapping]) -> list[tuple[int, int]]:
    """The stream's frames, (scene_id, im_id), in the order the records first show them
    (stream order: the loop records targets frame by frame)."""
    seen: dict[tuple[int, int], None] = {}
    for r in records:
        seen.setdefault((int(r["scene_id"]), int(r["im_id"])), None)
    return list(seen)


def target_results(records: Sequence[Mapping], gt) -> tuple[list[int], list[TargetResult]]:
    """``(frame index, result)`` of each scorable record, in stream order: the frame's
    0-based position in :func:`frame_order`, and the record's top-1 box against the visible
    box of the best-matching instance of its object (a target with no instance of its object
    is skipped, and a record without a box is a miss, as in
    :func:`ossid.run.detection_metrics`). ``records``: ``records.json``'s
    dicts (``scene_id``, ``im_id``, ``obj_id``, ``box`` [x0, y0, x1, y1] pixels or None,
    ``score``); ``gt``: a :class:`ossid.online.GroundTruthStore`."""
    index = {f: k for k, f in enumerate(frame_order(records))}
    frames, results = [], []
    for r in records:
        s, i, o = int(r["scene_id"]), int(r["im_id"]), int(r["obj_id"])
        _, boxes, _ = gt_boxes_masks(gt, s, i, o)
        if not boxes:
            continue
        k = index[(s, i)]
        box = r.get("box")
        if box is None:
            results.append(TargetResult(k, o, tuple(boxes[0]), None))
        else:
            best = boxes[int(np.argmax([box_iou(box, b) for b in boxes]))]
            results.append(TargetResult(k, o, tuple(best), tuple(box), float(r["score"])))
        frames.append(k)
    return frames, results


def online_map(records: Sequence[Mapping], gt, grid: Sequence[int]) -> np.ndarray:
    """(G,) percent: for each ``n`` of ``grid``, mAP@0.5 (:func:`ossid.evaluation.mean_ap`)
    of the records of the stream's first ``n`` frames; NaN where that prefix has no
    scorable target or ``n`` exceeds the stream's frames. ``records`` and ``gt`` as in
    :func:`target_results`."""
    frames, results = target_results(records, gt)
    n_frames = len(frame_order(records))
    out = np.full(len(grid), np.nan)
    for g, n in enumerate(grid):
        if n > n_frames:
            continue
        prefix = [res for f, res in zip(frames, results) if f < n]
        if prefix:
            out[g] = mean_ap(prefix)["map50"]
    return out


def stream_band(
    per_stream: np.ndarray, n_boot: int = N_BOOT, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(mean, lo, hi)``, each (G,): at each grid point, the mean of the finite entries of
    ``per_stream`` (S, G) and its 95% bootstrap interval over those streams
    (:func:`ossid.common.interval_of_mean`; each point's draws from a generator seeded with
    ``seed``, so a point's band does not depend on the grid); NaN where none is finite."""
    per_stream = np.asarray(per_stream, float)
    g = per_stream.shape[1]
    mean, lo, hi = np.full(g, np.nan), np.full(g, np.nan), np.full(g, np.nan)
    for j in range(g):
        iv = interval_of_mean(per_stream[:, j].tolist(), n_boot, np.random.default_rng(seed))
        if iv.value is not None:
            mean[j], (lo[j], hi[j]) = iv.value, iv.ci95
    return mean, lo, hi


def runs_learning_curve(
    runs: Mapping[str, Sequence[Sequence[Mapping]]],
    truths: Sequence,
    every: int = 1,
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> LearningCurve:
    """The learning curve of ``runs`` {variant: one records list per stream}, the streams
    in the same order for every variant, ``truths`` the streams' ground-truth stores in that
    order; the grid every ``every`` frames up to the longest stream."""
    n_streams = len(truths)
    for v, per in runs.items():
        if len(per) != n_streams:
            raise ValueError(f"{v}: {len(per)} streams of records, {n_streams} ground truths")
    longest = max((len(frame_order(recs)) for per in runs.values() for recs in per), default=0)
    grid = frame_grid(longest, every)
    curves = []
    for v, per in runs.items():
        rows = np.array([online_map(recs, gt, grid) for recs, gt in zip(per, truths)], float)
        rows = rows.reshape(n_streams, len(grid))
        curves.append(VariantCurve(v, rows, *stream_band(rows, n_boot, seed)))
    return LearningCurve(grid, tuple(curves), n_streams, n_boot)


def experiment_runs(out: Path, results: dict, cell: int = 0) -> dict[str, list[Path]]:
    """{variant: each stream's run folder} of one cell of an experiment's ``results.json``
    content (``results``), in stream order; the folders under the experiment's ``out``."""
    variants = results["cells"][cell]["variants"]
    return {v: [Path(out) / r for r in m["runs"]] for v, m in variants.items()}


def stream_data(out: Path, run_dir: Path) -> Path:
    """The dataset a run of an experiment ran on: ``out/data/DATA_ID`` for a run folder
    ``out/runs/DATA_ID/VARIANT-KEY`` (:mod:`ossid.experiment.run`'s layout)."""
    return Path(out) / "data" / Path(run_dir).parent.name


def read_records(run_dir: Path) -> list[dict]:
    """A run's ``records.json`` as written (one dict per target, in stream order)."""
    return json.loads((Path(run_dir) / "records.json").read_text())


def experiment_learning_curve(
    out: Path,
    results: dict,
    split: str = "test",
    cell: int = 0,
    every: int = 1,
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> LearningCurve:
    """The learning curve of one cell of a finished experiment in ``out`` (``results``:
    its ``results.json`` content), scored against each stream's ground truth (``split``)."""

    runs = experiment_runs(out, results, cell)
    first = next(iter(runs.values()))
    truths = [GroundTruthStore(stream_data(out, r), split) for r in first]
    records = {v: [read_records(r) for r in dirs] for v, dirs in runs.items()}
    return runs_learning_curve(records, truths, every, n_boot, seed)


def plot_learning_curve(
    curve: LearningCurve, path: Path, labels: Mapping[str, str] | None = None
) -> Path:
    """Writes the figure (PNG, atomically) to ``path``: x frames seen, y online mAP@0.5 (%),
    a line per variant (named by ``labels`` {variant: name}, else the variant) with its
    shaded 95% band over the streams. Returns ``path``."""
    plt = pyplot()
    labels = dict(labels or {})
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=130)
    x = curve.frames
    top = 0.0
    for k, c in enumerate(curve.curves):
        colour = f"C{k}"
        ok = np.isfinite(c.mean)
        ax.plot(
            x[ok],
            c.mean[ok],
            color=colour,
            lw=1.8,
            # a marker and a dash per variant: lines that coincide stay told apart
            ls=LINE_STYLES[k % len(LINE_STYLES)],
            marker=MARKERS[k % len(MARKERS)] if len(x) <= 40 else None,
            ms=4,
            mfc="none",
            label=labels.get(c.variant, c.variant),
            zorder=3,
        )
        if curve.streams > 1:
            ax.fill_between(x[ok], c.lo[ok], c.hi[ok], color=colour, alpha=0.15, lw=0)
        if ok.any():
            top = max(top, float(np.nanmax(np.r_[c.mean[ok], c.hi[ok]])))
    ax.set_xlabel("frames seen")
    ax.set_ylabel("online detection mAP@0.5 (%)")
    ax.set_ylim(-2.0, min(102.0, top * 1.1 + 5) if top > 0 else 10.0)
    if len(x):
        ax.set_xlim(0.5, x[-1] + 0.5)
        if x[-1] <= 12:
            ax.set_xticks(range(1, int(x[-1]) + 1))
    band = "" if curve.streams < 2 else ", 95% bootstrap band over the streams"
    ax.set_title(f"online learning curve: mean over {curve.streams} stream(s){band}", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best", framealpha=0.85)
    fig.tight_layout()
    save_figure(fig, path, bbox_inches="tight", pad_inches=0.08)
    return Path(path)
