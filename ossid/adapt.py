"""The experiment harness: ``ossid adapt CONFIG --out RUN_DIR [key=value ...]``.

Runs the variants a config names on one dataset and writes, under RUN_DIR:
``config_resolved.json``; per variant ``VARIANT/results.csv`` (BOP), ``VARIANT/detections.json``
(COCO-style), ``VARIANT/records.json``, a checkpoint ``VARIANT/state.pt`` (a killed run
resumes from it), ``VARIANT/snapshots/`` (detector weights after each round); then
``metrics.json``, ``table.md`` (the paper's Table I layout) and the figures.
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import torch

from ossid.online import VARIANTS, AdaptConfig
from sim.bop_writer import atomic_write_text

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class ExperimentConfig:
    name: str = "adapt"
    data: str = "runs/demo/data"
    split: str = "test"
    max_frames: int | None = None
    variants: tuple[str, ...] = ("baseline", "zephyr", "ossid", "oracle")
    detector: str = "weights/detector_pretrain.pt"
    scorer: str = "weights/scorer_pretrain.pt"
    icp: bool = False
    pose_cache: bool = True  # variants share identical pose searches (RUN_DIR/pose_cache)
    snapshot_eval_stride: int = 3  # snapshot mAP on every 3rd frame of the stream
    adapt: AdaptConfig = field(default_factory=AdaptConfig)

    def __post_init__(self) -> None:
        from sim.configlib import ConfigError

        bad = [v for v in self.variants if v not in VARIANTS]
        if bad:
            raise ConfigError("variants", bad, f"not in {', '.join(VARIANTS)}")


class LoopDetector:
    def __init__(self, object_detector, names):
        self.od, self.names = object_detector, names

    def detect(self, rgb, obj_id):
        return self.od.detect(rgb, obj_id, self.names[obj_id])

    def refresh(self):
        self.od.refresh()

    def warm_up(self, obj_ids) -> None:
        """Templates rendered or read once before the stream (not charged to frames)."""
        for o in obj_ids:
            self.od.template_set(o, self.names[o])


class LoopPose:
    """The pose estimator on the stream's objects, sharing each frame's feature context;
    with a ``cache`` (:class:`ossid.pose_cache.PoseCache`), identical searches are computed
    once per run directory."""

    def __init__(self, estimator, objects, cache=None):
        self.estimator, self.objects, self._ctx = estimator, objects, (None, None)
        self.cache = cache

    def estimate(self, o, obj_id, region):
        from ossid.pose_scorer import FrameContext

        entry = None
        if self.cache is not None:
            entry = self.cache.entry(o.scene_id, o.im_id, obj_id, region, o.depth_mm.shape)
            hit = self.cache.get(entry)
            if hit is not None:
                return hit
        key = (o.scene_id, o.im_id)
        if self._ctx[0] != key:
            self._ctx = (key, FrameContext.from_frame(o.rgb, o.depth_mm / 1000.0, o.K))
        est = self.estimator.estimate(o, self.objects.get(obj_id), region, self._ctx[1])
        if entry is not None:
            self.cache.put(entry, est)
        return est

    def warm_up(self, obj_ids) -> None:
        """Per-object model data (surface sample, PPF table, template SIFT) built once."""
        from ossid.pose_hypotheses import model_ppf, template_sift

        for o in obj_ids:
            obj = self.objects.get(o)
            model_ppf(obj, self.estimator.cfg.hypotheses)
            if self.estimator.cfg.appearance and obj.templates is not None:
                template_sift(obj)


def run_variant(
    exp: ExperimentConfig, variant: str, out: Path, progress=None, settings_key: str | None = None
) -> dict:
    """Runs one variant (resuming from its checkpoint) and returns its raw outputs. With a
    ``settings_key``, a checkpoint written under other settings is discarded (the variant
    starts over) instead of being resumed."""
    from ossid.detector_infer import ObjectDetector
    from ossid.finetune import FinetuneConfig, Finetuner, TemplateBank
    from ossid.online import run_online, run_transductive
    from ossid.pose_estimate import PoseConfig, PoseEstimator, load_scorer
    from ossid.pose_run import ObjectCache
    from ossid.pseudo_label import Labeler
    from ossid.stream import GroundTruthStore, Stream

    out.mkdir(parents=True, exist_ok=True)
    if settings_key is not None:
        _discard_stale_checkpoint(out, settings_key)
    stream = Stream(exp.data, exp.split, exp.max_frames)
    scorer = load_scorer(exp.scorer)
    calibrated = scorer.meta.get(
        "confidence_threshold" if exp.adapt.accept_on == "confidence" else "threshold"
    )
    threshold = exp.adapt.threshold if exp.adapt.threshold is not None else calibrated
    cfg = replace(exp.adapt, variant=variant, threshold=threshold)
    od = ObjectDetector(exp.detector, cfg.n_templates)
    detector = LoopDetector(od, stream.names)
    pose_cfg = PoseConfig(icp=exp.icp)
    cache = None
    if exp.pose_cache:
        from ossid.pose_cache import PoseCache, model_digest, settings_key

        key = settings_key(asdict(pose_cfg), model_digest(scorer.model), exp.data, exp.split)
        cache = PoseCache(out.parent / "pose_cache" / key)
    pose = LoopPose(PoseEstimator(scorer.model, pose_cfg), ObjectCache.for_dataset(exp.data), cache)
    bank = TemplateBank(stream.names)
    labeler = Labeler(stream, bank, cfg.visib_delta_mm, cfg.min_label_px)
    finetuner = Finetuner(
        od.model,
        stream.rgb,
        bank,
        FinetuneConfig(cfg.batch, cfg.lr, cfg.weight_decay, od.scale, cfg.seed),
    )
    snaps = out / "snapshots"
    snaps.mkdir(exist_ok=True)
    frames_seen = {}

    def on_round(state):
        seen = len({(r.scene_id, r.im_id) for r in state.records})
        frames_seen[state.rounds] = seen
        torch.save(
            {"model": od.model.state_dict(), "round": state.rounds, "frames_seen": seen},
            snaps / f"round_{state.rounds:03d}.pt",
        )

    gt = GroundTruthStore(exp.data, exp.split) if variant == "oracle" else None
    obj_ids = sorted({t.obj_id for t in stream.targets()})
    detector.warm_up(obj_ids)
    pose.warm_up(obj_ids)
    for o in obj_ids:
        bank.set(o)
    t0 = time.perf_counter()
    try:
        if variant == "transductive":
            state = run_transductive(stream, cfg, detector, pose, labeler, finetuner, progress)
        else:
            state = run_online(
                stream,
                cfg,
                detector,
                pose,
                labeler,
                finetuner,
                gt,
                out / "state.pt",
                progress,
                on_round,
            )
    finally:
        labeler.close()
    wall = time.perf_counter() - t0
    if variant == "transductive":
        on_round(state)
    torch.save({"model": od.model.state_dict()}, out / "detector_final.pt")
    return {"state": state, "cfg": cfg, "wall_s": wall, "stream": stream}


def _discard_stale_checkpoint(out: Path, key: str) -> None:
    import shutil

    marker = out / "settings_key"
    if (out / "state.pt").exists() and (not marker.exists() or marker.read_text() != key):
        log.warning("%s: checkpoint written under other settings; starting over", out)
        (out / "state.pt").unlink()
        shutil.rmtree(out / "snapshots", ignore_errors=True)
    atomic_write_text(marker, key)


def write_variant_outputs(out: Path, res: dict) -> None:
    from ossid.eval_pose import PoseEstimate, write_results_csv

    state = res["state"]
    per_image: dict = {}
    for r in state.records:
        per_image[(r.scene_id, r.im_id)] = per_image.get((r.scene_id, r.im_id), 0.0) + (
            r.t_detector + r.t_pose + r.t_finetune
        )
    rows = [
        PoseEstimate(
            r.scene_id,
            r.im_id,
            r.obj_id,
            r.pose_score,
            np.reshape(r.R, (3, 3)),
            np.asarray(r.t_mm),
            per_image[(r.scene_id, r.im_id)],
        )
        for r in state.records
        if r.R is not None
    ]
    write_results_csv(out / "results.csv", rows)
    dets = [
        {
            "scene_id": r.scene_id,
            "im_id": r.im_id,
            "category_id": r.obj_id,
            "bbox": [r.box[0], r.box[1], r.box[2] - r.box[0], r.box[3] - r.box[1]],
            "score": r.score,
            "segmentation": r.mask_rle,
        }
        for r in state.records
        if r.box is not None
    ]
    atomic_write_text(out / "detections.json", json.dumps(dets))
    atomic_write_text(out / "records.json", json.dumps([asdict(r) for r in state.records]))


def evaluate_variant(exp: ExperimentConfig, out: Path, res: dict) -> dict:
    """Metrics of one variant against the ground truth (after its run)."""
    from ossid.adapt_eval import detection_metrics, label_precision, pose_error_vs_score, timing
    from ossid.eval_pose import evaluate_poses
    from ossid.stream import GroundTruthStore

    state, stream = res["state"], res["stream"]
    gt = GroundTruthStore(exp.data, exp.split)
    det = detection_metrics(state.records, gt)
    pose = evaluate_poses(exp.data, out / "results.csv", exp.split, images=set(stream.frames()))
    t = timing(state.records, len(stream.frames()))
    return {
        "det_map50": det["map50"],
        "seg_miou": det["miou"],
        "pose_ar": pose["ar"],
        "pose_ar_parts": {k: pose[k] for k in ("ar_vsd", "ar_mssd", "ar_mspd")},
        "ms_per_frame": t["total"],
        "ms_breakdown": t,
        "frames": len(stream.frames()),
        "targets": len(state.records),
        "labels": len(state.labels),
        "rounds": state.rounds,
        "label_rounds": label_precision(state.records, gt, state.round_log),
        "threshold": res["cfg"].threshold,
        "accept_on": res["cfg"].accept_on,
        "wall_s": res["wall_s"],
        "score_vs_error": pose_error_vs_score(state.records, gt, stream.models()),
    }


def snapshot_curve(exp: ExperimentConfig, out: Path) -> list[dict]:
    """mAP@0.5 of the detector snapshots (initial, after each round) on every
    ``snapshot_eval_stride``-th frame of the stream (the paper's progress figure)."""
    from ossid.adapt_eval import detection_metrics
    from ossid.detector_infer import ObjectDetector
    from ossid.masks import rle
    from ossid.online import TargetRecord
    from ossid.stream import GroundTruthStore, Stream

    stream = Stream(exp.data, exp.split, exp.max_frames)
    gt = GroundTruthStore(exp.data, exp.split)
    frames = set(stream.frames()[:: exp.snapshot_eval_stride])
    targets = [t for t in stream.targets() if (t.scene_id, t.im_id) in frames]
    od = ObjectDetector(exp.detector, exp.adapt.n_templates)
    snaps = [(0, None)] + [
        (torch.load(p, weights_only=False)["frames_seen"], p)
        for p in sorted((out / "snapshots").glob("round_*.pt"))
    ]
    curve = []
    for seen, path in snaps:
        if path is not None:
            od.model.load_state_dict(torch.load(path, weights_only=False)["model"])
            od.refresh()
        recs = []
        for k, t in enumerate(targets):
            d = od.detect(stream.rgb(t.scene_id, t.im_id), t.obj_id, stream.names[t.obj_id], 1)
            recs.append(
                TargetRecord(
                    k,
                    t.scene_id,
                    t.im_id,
                    t.obj_id,
                    [float(v) for v in d.boxes[0]] if len(d.boxes) else None,
                    float(d.scores[0]) if len(d.boxes) else 0.0,
                    rle(d.masks[0].numpy()) if len(d.boxes) else None,
                )
            )
        m = detection_metrics(recs, gt)
        curve.append({"frames_seen": seen, "map50": m["map50"], "miou": m["miou"]})
    return curve


def table_md(metrics: dict) -> str:
    """The paper's Table I layout: rows are metrics, columns the variants."""
    names = {
        "baseline": "DTOID-like (pretrained)",
        "zephyr": "ZePHyR-like (full frame)",
        "ossid": "OSSID",
        "ossid_conf_filter": "OSSID conf. filter",
        "oracle": "Oracle",
        "transductive": "Transductive",
    }
    vs = [v for v in VARIANTS if v in metrics]
    lines = ["| | " + " | ".join(names[v] for v in vs) + " |", "|---" * (len(vs) + 1) + "|"]
    for key, label, fmt in (
        ("det_map50", "Detection mAP@0.5", "{:.1f}"),
        ("seg_miou", "Mask mIoU", "{:.1f}"),
        ("pose_ar", "Pose AR", "{:.1f}"),
        ("ms_per_frame", "Time per frame (ms, CPU)", "{:.0f}"),
    ):
        lines.append(f"| {label} | " + " | ".join(fmt.format(metrics[v][key]) for v in vs) + " |")
    return "\n".join(lines) + "\n"
