"""Score calibration (``ossid calibrate-scorer``): pose error against score on pretrain-object
validation data (the paper's Fig. 2), and the acceptance threshold the OSSID loop uses.

Each validation instance is estimated inside its visible box enlarged 1.2x (the kind of crop
the loop feeds the estimator); its best pose's MSSD (symmetry-aware, / diameter) and mean
translation error are recorded with its score. The threshold is the lowest score above which
the accepted poses are reliably correct: precision (MSSD < 0.1 diameter) >= ``min_precision``
and mean translation error < ``max_mean_error_mm``, with at least ``min_accepted`` poses.
It is written into the scorer's weights file, where the loop reads it.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np
import torch

from ossid.pose_errors import mssd, symmetry_transforms
from ossid.pose_estimate import PoseConfig, PoseEstimator, load_scorer
from ossid.pose_hypotheses import Region
from ossid.pose_run import ObjectCache, _xywh, enlarge
from ossid.pose_scorer import FrameContext
from sim.bop_reader import open_bop


def calibration_records(
    root, split: str, scorer_path, cfg: PoseConfig | None = None, max_targets=None, progress=None
) -> list[dict]:
    """One record per instance (visib_fract >= 0.3): score, mssd_frac, t_err_mm, obj_id."""
    obs, gt = open_bop(root, split)
    models = obs.models()
    estimator = PoseEstimator(load_scorer(scorer_path).model, cfg or PoseConfig())
    objects = ObjectCache.for_dataset(root)
    jobs = [
        (s, i, g)
        for s in obs.scene_ids()
        for i in obs.image_ids(s)
        for g in gt.instances(s, i)
        if (g.visib_fract or 0) >= 0.3 and g.bbox_visib is not None
    ][:max_targets]
    recs, key, ctx, syms = [], None, None, {}
    for n, (s, i, g) in enumerate(jobs):
        if key != (s, i):
            o = obs.observation(s, i)
            ctx, key = FrameContext.from_frame(o.rgb, o.depth_mm / 1000.0, o.K), (s, i)
        obj = objects.get(g.obj_id)
        region = Region(box=enlarge(_xywh(g.bbox_visib), 1.2, o.depth_mm.shape))
        est = estimator.estimate(o, obj, region, ctx)
        if est.T_cam_obj is None:
            continue
        model = models[g.obj_id]
        if g.obj_id not in syms:
            syms[g.obj_id] = symmetry_transforms(model.info)
        pts = model.vertices_mm[:: max(1, len(model.vertices_mm) // 1000)]
        e = mssd(
            est.T_cam_obj[:3, :3], est.T_cam_obj[:3, 3] * 1000, g.R, g.t_mm, pts, syms[g.obj_id]
        )
        recs.append(
            {
                "scene_id": s,
                "im_id": i,
                "obj_id": g.obj_id,
                "score": est.score,
                "mssd_frac": e / float(model.info["diameter"]),
                "t_err_mm": float(np.linalg.norm(est.T_cam_obj[:3, 3] * 1000 - g.t_mm)),
            }
        )
        if progress:
            progress(n + 1, len(jobs))
    return recs


def choose_threshold(
    records: list[dict],
    min_precision: float = 0.9,
    max_mean_error_mm: float = 20.0,
    min_accepted: int = 10,
    correct_mssd: float = 0.1,
) -> dict:
    """Lowest score threshold whose accepted set meets the bars; ``threshold`` None if none."""
    if not records:
        return {"threshold": None, "reason": "no records"}
    s = np.array([r["score"] for r in records])
    ok = np.array([r["mssd_frac"] < correct_mssd for r in records])
    err = np.array([r["t_err_mm"] for r in records])
    order = np.argsort(-s, kind="stable")
    prec = np.cumsum(ok[order]) / np.arange(1, len(s) + 1)
    mean_err = np.cumsum(err[order]) / np.arange(1, len(s) + 1)
    good = (prec >= min_precision) & (mean_err < max_mean_error_mm)
    good &= np.arange(1, len(s) + 1) >= min_accepted
    out = {
        "n": len(s),
        "overall_precision": float(ok.mean()),
        "min_precision": min_precision,
        "max_mean_error_mm": max_mean_error_mm,
        "correct": f"MSSD < {correct_mssd} x diameter",
    }
    if not good.any():
        return {**out, "threshold": None}
    k = int(np.nonzero(good)[0].max())  # the largest accepted set meeting the bars
    return {
        **out,
        "threshold": float(s[order][k]),
        "precision": float(prec[k]),
        "mean_t_err_mm": float(mean_err[k]),
        "accepted": k + 1,
        "accepted_fraction": (k + 1) / len(s),
    }


def plot_calibration(records: list[dict], choice: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = np.array([r["score"] for r in records])
    e = np.array([max(r["mssd_frac"], 1e-3) for r in records])
    fig, ax = plt.subplots(figsize=(5, 3.6), dpi=120)
    ok = e < 0.1
    ax.scatter(s[ok], e[ok], s=6, c="tab:green", label="MSSD < 0.1 d")
    ax.scatter(s[~ok], e[~ok], s=6, c="tab:red", label="MSSD >= 0.1 d")
    if choice.get("threshold") is not None:
        ax.axvline(choice["threshold"], color="k", ls="--", lw=1)
        ax.set_title(
            f"threshold {choice['threshold']:.2f}: precision {100 * choice['precision']:.0f}%"
            f" of {choice['accepted']}/{choice['n']}",
            fontsize=9,
        )
    ax.set_yscale("log")
    ax.set_xlabel("scorer score")
    ax.set_ylabel("MSSD / diameter")
    ax.legend(fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    fig.savefig(tmp)
    plt.close(fig)
    os.replace(tmp, path)


def write_threshold(scorer_path, choice: dict, records: list[dict]) -> None:
    """Stores the threshold and the calibration summary in the scorer weights (atomic)."""
    path = Path(scorer_path)
    state = torch.load(path, map_location="cpu", weights_only=False)
    state["threshold"] = choice.get("threshold")
    state["calibration"] = {**choice, "records": records}
    buf = io.BytesIO()
    torch.save(state, buf)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    tmp.write_bytes(buf.getvalue())
    os.replace(tmp, path)
