"""Pose estimation over a dataset's test targets (``ossid estimate-poses``).

Region modes: ``full`` (the whole frame), ``gt-box`` (each ground-truth instance's visible
box enlarged 1.2x: the upper bound of cropping, and the only mode that reads ground truth,
through one explicit call), ``detector`` (OSSID's crop from the detector: the union of the
boxes scoring >= 0.5 plus the top box, each enlarged 1.2x).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ossid.detection import ObjectDetector
from ossid.evaluation import ResultRow
from ossid.pose.estimator import PoseConfig, PoseEstimator, load_scorer
from ossid.pose.features import FrameContext
from ossid.pose.objects import ObjectCache
from ossid.pose.region import REGION_MODES, Region, enlarge, ossid_crop, xywh_to_xyxy
from sim.bop import open_bop
from sim.configlib import ConfigError


def region_detector(region: str, detector_path, n_templates: int) -> ObjectDetector | None:
    """The detector whose crops the ``detector`` region mode searches (None for the others)."""
    if region != "detector":
        return None
    if detector_path is None:
        raise ConfigError("--detector", None, "--region detector needs detector weights")
    return ObjectDetector(detector_path, n_templates)


def distinct_top(T: np.ndarray, scores: np.ndarray, k: int, diameter_m: float) -> list[int]:
    """Indices of the ``k`` best-scored poses whose centres are >= half a diameter apart
    (several instances of one object)."""
    picked: list[int] = []
    for i in np.argsort(-scores, kind="stable"):
        if all(np.linalg.norm(T[i, :3, 3] - T[j, :3, 3]) >= 0.5 * diameter_m for j in picked):
            picked.append(int(i))
        if len(picked) >= k:
            break
    return picked


def estimate_dataset(
    root: str | Path,
    scorer_path: str | Path,
    region: str = "full",
    split: str = "test",
    detector_path: str | Path | None = None,
    cfg: PoseConfig | None = None,
    max_images: int | None = None,
    n_templates: int = 10,
    progress=None,
) -> tuple[list[ResultRow], list[dict]]:
    """Estimates of every test target: (BOP result rows, one timing record per target)."""
    if region not in REGION_MODES:
        raise ConfigError("--region", region, f"not one of {', '.join(REGION_MODES)}")
    obs, gt = open_bop(root, split)
    targets = obs.targets()
    if max_images is not None:
        keep = sorted({(t.scene_id, t.im_id) for t in targets})[:max_images]
        targets = [t for t in targets if (t.scene_id, t.im_id) in set(keep)]
    scorer = load_scorer(scorer_path)
    estimator = PoseEstimator(scorer.model, cfg or PoseConfig())
    objects = ObjectCache.for_dataset(root)
    detector = region_detector(region, detector_path, n_templates)
    for obj_id in sorted({t.obj_id for t in targets}):  # per-object data, not charged to frames
        estimator.prepare(objects.get(obj_id))
    rows: list[ResultRow] = []
    timing: list[dict] = []
    frame_key, ctx, o = None, None, None
    image_rows: list[ResultRow] = []
    image_time = 0.0

    def flush():
        rows.extend(
            ResultRow(r.scene_id, r.im_id, r.obj_id, r.score, r.R, r.t_mm, image_time)
            for r in image_rows
        )

    for n, t in enumerate(targets):
        if frame_key != (t.scene_id, t.im_id):
            flush()
            image_rows, image_time = [], 0.0
            o = obs.observation(t.scene_id, t.im_id)
            t0 = time.perf_counter()
            ctx = FrameContext.from_frame(o.rgb, o.depth_mm.astype(np.float32) / 1000, o.K)
            image_time += time.perf_counter() - t0
            frame_key = (t.scene_id, t.im_id)
        obj = objects.get(t.obj_id)
        t0 = time.perf_counter()
        if region == "gt-box":  # the one ground-truth door: the upper bound of cropping
            regions = [
                Region(box=enlarge(xywh_to_xyxy(g.bbox_visib), 1.2, o.depth_mm.shape))
                for g in gt.instances(t.scene_id, t.im_id)
                if g.obj_id == t.obj_id and g.bbox_visib is not None
            ][: t.inst_count]
        elif region == "detector":
            d = detector.detect(o.rgb, t.obj_id, objects.names[t.obj_id], mask_top=0)
            regions = [Region(mask=ossid_crop(d.boxes.numpy(), d.scores.numpy(), o.rgb.shape[:2]))]
        else:
            regions = [None]
        t_det = time.perf_counter() - t0
        rec = {"scene_id": t.scene_id, "im_id": t.im_id, "obj_id": t.obj_id, "detector": t_det}
        for reg in regions:
            est = estimator.estimate(o, obj, reg, ctx)
            for k, v in est.times.items():
                rec[k] = rec.get(k, 0.0) + v
            rec["n_hypotheses"] = rec.get("n_hypotheses", 0) + est.n_hypotheses
            if est.T_cam_obj is None:
                continue
            k = 1 if (region == "gt-box" or len(regions) > 1) else t.inst_count
            picks = [0] if k == 1 else distinct_top(est.all_T, est.all_scores, k, obj.diameter_m)
            for j, i in enumerate(picks):
                T = est.T_cam_obj if j == 0 else est.all_T[i]
                s = est.score if j == 0 else float(est.all_scores[i])
                image_rows.append(
                    ResultRow(t.scene_id, t.im_id, t.obj_id, s, T[:3, :3], T[:3, 3] * 1000)
                )
        rec["total"] = time.perf_counter() - t0
        image_time += rec["total"]
        timing.append(rec)
        if progress:
            progress(n + 1, len(targets))
    flush()
    return rows, timing


def summarise_times(timing: list[dict]) -> dict:
    """Median seconds per target of each stage, and of the total."""
    keys = sorted({k for r in timing for k in r if k not in ("scene_id", "im_id", "obj_id")})
    return {k: float(np.median([r.get(k, 0.0) for r in timing])) for k in keys} if timing else {}
