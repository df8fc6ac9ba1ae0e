"""One frame's detections before and after adaptation, side by side.

The frame is the last one of an experiment's first stream; the left panel holds the top-1
boxes the pretrained detector (the ``baseline`` variant) recorded for the frame's targets,
the right one OSSID's (the ``ossid`` variant: its detector after every finetune round that
ended before this frame, as the loop recorded it). Each object has its colour in both panels;
its ground-truth box (the visible mask's tight box) is drawn thin in grey. The ground truth
is read here, for the figure only (evaluation, after the runs).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ossid.evaluation import box_iou, gt_boxes_masks
from ossid.figures.learning_curve import (
    experiment_runs,
    frame_order,
    pyplot,
    read_records,
    save_figure,
    stream_data,
)
from ossid.online import GroundTruthStore
from sim.bop import BopObservations, model_names

#: IoU with the ground-truth box at which a box counts as correct (mAP@0.5's)
IOU_CORRECT = 0.5


@dataclass(frozen=True)
class FrameBox:
    """One target of the frame in one panel: ``obj_id``, its display ``name``, ``box``
    [x0, y0, x1, y1] pixels (None: no detection) and ``score``, ``gt_box`` the visible box
    of the best-matching instance (None: no visible instance), ``iou`` of the two (0 without
    either)."""

    obj_id: int
    name: str
    box: tuple[float, float, float, float] | None
    score: float
    gt_box: tuple[float, float, float, float] | None
    iou: float

    @property
    def correct(self) -> bool:
        return self.box is not None and self.gt_box is not None and self.iou >= IOU_CORRECT


@dataclass(frozen=True)
class BeforeAfter:
    """The figure's content: ``rgb`` (H, W, 3) uint8 of frame (``scene_id``, ``im_id``),
    the ``frame`` index in its stream (0-based) of ``n_frames``; ``before`` and ``after``
    one :class:`FrameBox` per target of the frame (the same objects, in the same order);
    ``after_rounds`` the finetune rounds OSSID had completed before the frame."""

    rgb: np.ndarray
    scene_id: int
    im_id: int
    frame: int
    n_frames: int
    before: tuple[FrameBox, ...]
    after: tuple[FrameBox, ...]
    after_rounds: int


def display_name(name: str, obj_id: int) -> str:
    """A short label of an object: ``ycb/006_mustard_bottle`` -> ``mustard bottle``; a name
    that is a path (``bop/...``) -> ``obj N``."""
    if name.startswith("bop/"):
        return f"obj {obj_id}"
    stem = name.rsplit("/", 1)[-1]
    head, _, tail = stem.partition("_")
    return (tail if head.isdigit() and tail else stem).replace("_", " ")


def frame_boxes(
    records: Sequence[Mapping], frame: tuple[int, int], gt, names: Mapping[int, str]
) -> tuple[FrameBox, ...]:
    """The :class:`FrameBox` of each record of ``frame`` (scene_id, im_id), by object id.
    ``records``: ``records.json``'s dicts; ``gt``: a ground-truth store (``instances``,
    ``mask_visib``); ``names``: {obj_id: display name}."""
    out = []
    for r in records:
        if (int(r["scene_id"]), int(r["im_id"])) != frame:
            continue
        o = int(r["obj_id"])
        _, boxes, _ = gt_boxes_masks(gt, frame[0], frame[1], o)
        box = None if r.get("box") is None else tuple(float(x) for x in r["box"])
        gt_box, iou = (tuple(boxes[0]) if boxes else None), 0.0
        if box is not None and boxes:
            ious = [box_iou(box, b) for b in boxes]
            k = int(np.argmax(ious))
            gt_box, iou = tuple(boxes[k]), float(ious[k])
        score = float(r.get("score") or 0.0)
        out.append(FrameBox(o, names.get(o, f"obj {o}"), box, score, gt_box, iou))
    return tuple(sorted(out, key=lambda b: b.obj_id))


def experiment_before_after(
    out: Path,
    results: dict,
    split: str = "test",
    cell: int = 0,
    before: str = "baseline",
    after: str = "ossid",
) -> BeforeAfter:
    """The last frame of the first stream of one cell of a finished experiment in ``out``
    (``results``: its ``results.json`` content): the ``before`` and ``after`` variants'
    recorded boxes on it; the rgb from the stream's BOP folder (:mod:`sim.bop`)."""

    runs = experiment_runs(out, results, cell)
    for v in (before, after):
        if v not in runs:
            raise KeyError(f"variant {v!r}: not in the experiment ({', '.join(runs)})")
    rec_b, rec_a = read_records(runs[before][0]), read_records(runs[after][0])
    frames = frame_order(rec_b)
    if not frames:
        raise ValueError(f"{runs[before][0]}: no records")
    frame = frames[-1]
    data = stream_data(out, runs[before][0])
    gt = GroundTruthStore(data, split)
    names = {o: display_name(n, o) for o, n in model_names(data, required=False).items()}
    rgb = BopObservations(data, split).observation(*frame).rgb
    on_frame = [r for r in rec_a if (int(r["scene_id"]), int(r["im_id"])) == frame]
    rounds = max((int(r.get("round", 0)) for r in on_frame), default=0)
    return BeforeAfter(
        rgb=rgb,
        scene_id=frame[0],
        im_id=frame[1],
        frame=len(frames) - 1,
        n_frames=len(frames),
        before=frame_boxes(rec_b, frame, gt, names),
        after=frame_boxes(rec_a, frame, gt, names),
        after_rounds=rounds,
    )


def _rect(plt, box, **kw):
    x0, y0, x1, y1 = box
    return plt.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, **kw)


def plot_before_after(
    fig_data: BeforeAfter,
    path: Path,
    titles: tuple[str, str] = ("pretrained detector", "OSSID"),
) -> Path:
    """Writes the two-panel figure (PNG, atomically) to ``path``: "before adaptation" (the
    ``before`` boxes) and "after adaptation" (the ``after`` ones) on the frame's image, a
    colour per object (the same in both), a box dashed where its IoU with the ground truth
    is < 0.5, the ground-truth boxes thin in grey; below each panel, a legend (each object's
    name, score and IoU) and how many of the frame's targets it got right. Returns
    ``path``."""
    plt = pyplot()
    from matplotlib.lines import Line2D

    rgb = fig_data.rgb
    h, w = rgb.shape[:2]
    objs = sorted({b.obj_id for b in (*fig_data.before, *fig_data.after)})
    cmap = plt.get_cmap("tab10")
    colour = {o: cmap(k % 10) for k, o in enumerate(objs)}
    width = 12.0
    fig, axes = plt.subplots(
        1, 2, figsize=(width, width / 2 * h / w + 1.2), dpi=110, layout="constrained"
    )
    lw = max(1.5, 2.0 * w / 640)
    font = 8
    heads = (
        f"before adaptation: {titles[0]}",
        f"after adaptation: {titles[1]} ({fig_data.after_rounds} finetune round(s) before)",
    )
    for ax, head, boxes in zip(axes, heads, (fig_data.before, fig_data.after)):
        ax.imshow(rgb)
        ax.set_xlim(0, w)
        ax.set_ylim(h, 0)
        ax.set_xticks([])
        ax.set_yticks([])
        for b in boxes:
            if b.gt_box is not None:
                ax.add_patch(_rect(plt, b.gt_box, lw=1.0, ec="0.8", ls="-"))
        handles = []
        for b in boxes:
            c = colour[b.obj_id]
            style = "-" if b.correct else "--"
            if b.box is not None:
                ax.add_patch(_rect(plt, b.box, lw=lw, ec=c, ls=style))
                what = f"{b.name} {b.score:.2f} (IoU {b.iou:.2f})"
            else:
                what = f"{b.name}: no box"
            handles.append(Line2D([], [], color=c, lw=2.0, ls=style, label=what))
        right = sum(b.correct for b in boxes)
        ax.set_title(head, fontsize=9)
        ax.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, -0.01),
            ncol=2 if len(handles) > 3 else 1,
            fontsize=font,
            frameon=False,
            title=f"{right} of {len(boxes)} right (IoU >= {IOU_CORRECT:g}): object, score "
            "(IoU); dashed: wrong; thin grey: ground truth",
            title_fontsize=font,
        )
    fig.suptitle(
        f"frame {fig_data.frame + 1} of {fig_data.n_frames} of the first stream "
        f"(scene {fig_data.scene_id}, image {fig_data.im_id})",
        fontsize=10,
    )
    save_figure(fig, path, bbox_inches="tight", pad_inches=0.08)
    return Path(path)
