"""The detector snapshots of a run (after each finetune round) scored on the stream."""

from __future__ import annotations

from pathlib import Path

import torch

from ossid.common import rle
from ossid.detection import ObjectDetector
from ossid.online import DetectionPart, GroundTruthStore, Stream, TargetRecord
from ossid.run.config import RunConfig
from ossid.run.metrics import detection_metrics
from ossid.templates import TemplateConfig


def snapshot_files(variant_dir: Path) -> list[Path]:
    """A variant's detector snapshots ``snapshots/round_NNN.pt``, in round order."""
    return sorted((Path(variant_dir) / "snapshots").glob("round_*.pt"))


def load_snapshot(od: ObjectDetector, path: Path) -> None:
    """Puts a snapshot's weights into ``od`` (and drops its cached template codes)."""
    od.model.load_state_dict(torch.load(path, weights_only=True)["model"])
    od.refresh()


def snapshot_curve(exp: RunConfig, out: Path) -> list[dict]:
    """mAP@0.5 of the detector snapshots (initial, after each round) on every
    ``snapshot_eval_stride``-th frame of the stream (the paper's progress figure)."""

    stream = Stream(exp.data, exp.split, exp.max_frames, exp.targets)
    gt = GroundTruthStore(exp.data, exp.split)
    od = ObjectDetector(
        exp.detector, exp.adapt.n_templates, TemplateConfig(n_inplane=exp.adapt.n_inplane)
    )
    snaps = [(0, None)] + [
        (torch.load(p, weights_only=True)["frames_seen"], p) for p in snapshot_files(out)
    ]
    curve = []
    for seen, path in snaps:
        if path is not None:
            load_snapshot(od, path)
        m = snapshot_metrics(exp, od, stream, gt)
        curve.append({"frames_seen": seen, "map50": m["map50"], "miou": m["miou"]})
    return curve


def snapshot_metrics(
    exp: RunConfig, od: ObjectDetector, stream: Stream, gt: GroundTruthStore
) -> dict:
    """Detection metrics of detector ``od`` as it is (top-1 box per target) on every
    ``snapshot_eval_stride``-th frame of ``stream``."""
    frames = set(stream.frames()[:: exp.snapshot_eval_stride])
    targets = [t for t in stream.targets() if (t.scene_id, t.im_id) in frames]
    recs = []
    for k, t in enumerate(targets):
        d = od.detect(
            stream.rgb(t.scene_id, t.im_id), t.obj_id, stream.names[t.obj_id], 1, mask_top=1
        )
        recs.append(
            TargetRecord(
                k,
                t.scene_id,
                t.im_id,
                t.obj_id,
                DetectionPart(
                    [float(v) for v in d.boxes[0]] if len(d.boxes) else None,
                    float(d.scores[0]) if len(d.boxes) else 0.0,
                    rle(d.masks[0].numpy()) if len(d.boxes) else None,
                ),
            )
        )
    return detection_metrics(recs, gt)
