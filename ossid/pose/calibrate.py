"""Score calibration (``ossid calibrate-scorer``): pose error against score on pretrain-object
validation data (the paper's Fig. 2), and the acceptance threshold the OSSID loop uses.

Each validation instance is estimated inside its visible box enlarged 1.2x (``gt-box``) or
inside OSSID's crop from the pretrained detector (``detector``: the crops the loop feeds the
estimator, wrong objects included); its best pose's MSSD (symmetry-aware, / diameter) and
translation error are recorded with its score and its depth-agreement confidence. A threshold
is the lowest value above which the accepted poses are reliably correct: precision >=
``min_precision`` and mean translation error < ``max_mean_error_mm``, with at least
``min_accepted`` poses, where *correct* is MSSD < 0.1 diameter (``mssd``: a right pose) or
translation error < 0.1 diameter (``translation``: a right pseudo-label; the label is the
rendered mask, which a pose flipped about a near-symmetry still gets right). Thresholds on
the score and on the confidence are written into the scorer's weights file, where the loop
reads them. Validation data are pretrain objects, never the test objects.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import torch

from ossid.common.plotting import pyplot, save_figure
from ossid.evaluation import mssd, symmetry_transforms
from ossid.pose.estimate_poses import region_detector
from ossid.pose.estimator import PoseConfig, PoseEstimator, load_scorer
from ossid.pose.features import FrameContext
from ossid.pose.objects import ObjectCache
from ossid.pose.region import Region, enlarge, ossid_crop, xywh_to_xyxy
from sim.atomic import atomic_torch_save
from sim.bop import open_bop
from sim.configlib import ConfigError

# ``--correct``: the record field that decides whether a pose is correct (< 0.1 diameter)
ERROR_FIELDS = {"mssd": "mssd_frac", "translation": "t_err_frac"}


def calibration_records(
    root,
    split: str,
    scorer_path,
    cfg: PoseConfig | None = None,
    max_targets=None,
    progress=None,
    region_mode: str = "gt-box",
    detector_path=None,
    n_templates: int = 10,
) -> list[dict]:
    """One record per instance (visib_fract >= 0.3): score, confidence (and its depth-agreement
    counts), mssd_frac, t_err_mm, t_err_frac (/ diameter), obj_id."""
    if region_mode not in ("gt-box", "detector", "full"):
        raise ConfigError("--region", region_mode, "not one of gt-box, detector, full")
    obs, gt = open_bop(root, split)
    models = obs.models()
    estimator = PoseEstimator(load_scorer(scorer_path).model, cfg or PoseConfig())
    objects = ObjectCache.for_dataset(root)
    detector = (
        None if region_mode == "full" else region_detector(region_mode, detector_path, n_templates)
    )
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
        if region_mode == "full":  # the whole frame, as OSSID's warm-up and fallbacks pose
            region = None
        elif detector is None:
            region = Region(box=enlarge(xywh_to_xyxy(g.bbox_visib), 1.2, o.depth_mm.shape))
        else:
            d = detector.detect(o.rgb, g.obj_id, objects.names[g.obj_id], mask_top=0)
            if len(d.boxes) == 0:
                continue
            crop = ossid_crop(d.boxes.numpy(), d.scores.numpy(), o.depth_mm.shape[:2])
            region = Region(mask=crop)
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
        t_err = float(np.linalg.norm(est.T_cam_obj[:3, 3] * 1000 - g.t_mm))
        recs.append(
            {
                "scene_id": s,
                "im_id": i,
                "obj_id": g.obj_id,
                "score": est.score,
                "confidence": est.confidence,
                "agreement": dataclasses.asdict(est.agreement),
                "mssd_frac": e / float(model.info["diameter"]),
                "t_err_mm": t_err,
                "t_err_frac": t_err / float(model.info["diameter"]),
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
    key: str = "score",
    correct: str = "mssd",
) -> dict:
    """Lowest threshold on ``records[i][key]`` ("score" or "confidence") whose accepted set
    meets the bars; ``threshold`` None if none."""
    if not records:
        return {"threshold": None, "reason": "no records"}
    s = np.array([r[key] for r in records])
    ok = np.array([r[ERROR_FIELDS[correct]] < correct_mssd for r in records])
    err = np.array([r["t_err_mm"] for r in records])
    order = np.argsort(-s, kind="stable")
    prec = np.cumsum(ok[order]) / np.arange(1, len(s) + 1)
    mean_err = np.cumsum(err[order]) / np.arange(1, len(s) + 1)
    good = (prec >= min_precision) & (mean_err < max_mean_error_mm)
    good &= np.arange(1, len(s) + 1) >= min_accepted
    out = {
        "on": key,
        "n": len(s),
        "overall_precision": float(ok.mean()),
        "min_precision": min_precision,
        "max_mean_error_mm": max_mean_error_mm,
        "correct": f"{correct} error < {correct_mssd} x diameter",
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


def choose_joint(
    records: list[dict],
    min_precision: float = 0.95,
    max_mean_error_mm: float = 20.0,
    min_accepted: int = 10,
    correct_mssd: float = 0.1,
    correct: str = "translation",
) -> dict:
    """Thresholds on the confidence (geometry: depth agreement) *and* the scorer's score
    (learned on colour as well as geometry: a model posed onto another object of similar
    shape scores low) accepting the most records with precision >= ``min_precision`` and
    mean translation error < ``max_mean_error_mm``: a pose is accepted when both exceed
    theirs. Candidate thresholds are the records' own values; ``None`` thresholds if no
    pair meets the bars."""
    out = {
        "on": "joint",
        "n": len(records),
        "min_precision": min_precision,
        "max_mean_error_mm": max_mean_error_mm,
        "correct": f"{correct} error < {correct_mssd} x diameter",
    }
    if not records:
        return {**out, "confidence": None, "score": None}
    c = np.array([r["confidence"] for r in records])
    s = np.array([r["score"] for r in records])
    ok = np.array([r[ERROR_FIELDS[correct]] < correct_mssd for r in records])
    err = np.array([r["t_err_mm"] for r in records])
    out["overall_precision"] = float(ok.mean())
    best = None
    # thresholds just below each record's value (accept = strictly greater, as the loop)
    c_cands = np.unique(np.concatenate([[-np.inf], np.nextafter(c, -np.inf)]))
    for tc in c_cands:
        keep_c = c > tc
        if keep_c.sum() < min_accepted:
            continue
        order = np.argsort(-s[keep_c], kind="stable")
        ok_c, err_c, s_c = ok[keep_c][order], err[keep_c][order], s[keep_c][order]
        n = np.arange(1, len(ok_c) + 1)
        prec, mean_err = np.cumsum(ok_c) / n, np.cumsum(err_c) / n
        # only cut between distinct scores (ties are accepted or rejected together)
        cut = np.r_[s_c[1:] < s_c[:-1], True]
        good = cut & (prec >= min_precision) & (mean_err < max_mean_error_mm) & (n >= min_accepted)
        if not good.any():
            continue
        k = int(np.nonzero(good)[0].max())
        ts = float(np.nextafter(s_c[k], -np.inf))  # accepts s_c[: k + 1], rejects the rest
        if best is None or k + 1 > best[0]:
            best = (k + 1, float(tc), ts, float(prec[k]), float(mean_err[k]))
    if best is None:
        return {**out, "confidence": None, "score": None}
    n_acc, tc, ts, prec, merr = best
    return {
        **out,
        "confidence": tc,
        "score": ts,
        "precision": prec,
        "mean_t_err_mm": merr,
        "accepted": n_acc,
        "accepted_fraction": n_acc / len(records),
    }


def any_bar_found(choices: dict) -> bool:
    """Whether a calibration found any bar: a ``score`` or ``confidence`` choice's
    ``threshold``, or the ``joint`` choice's pair (its ``confidence``)."""
    single = any(
        (choices.get(k) or {}).get("threshold") is not None for k in ("score", "confidence")
    )
    return single or (choices.get("joint") or {}).get("confidence") is not None


def check_thresholds(records: list[dict], thresholds: dict, correct: str = "translation") -> dict:
    """Precision and count of what ``thresholds`` ({"confidence": x, "score": y}, either None
    = no bar) accept on another calibration set."""
    ok = np.array([r[ERROR_FIELDS[correct]] < 0.1 for r in records], bool)
    keep = np.ones(len(records), bool)
    for key in ("confidence", "score"):
        t = thresholds.get(key)
        if t is not None:
            keep &= np.array([r[key] > t for r in records], bool)
    n = int(keep.sum())
    return {
        "n": len(records),
        "accepted": n,
        "precision": float(ok[keep].mean()) if n else float("nan"),
        "overall_precision": float(ok.mean()) if len(ok) else float("nan"),
    }


def plot_calibration(
    records: list[dict], choices: dict[str, dict], path: Path, correct: str = "mssd"
) -> None:
    """Pose error (MSSD or translation, / diameter) against the scorer's score and against the
    confidence, with thresholds."""
    plt = pyplot()
    e = np.array([max(r[ERROR_FIELDS[correct]], 1e-3) for r in records])
    ok = e < 0.1
    keys = [k for k in ("score", "confidence") if k in choices]
    fig, axes = plt.subplots(1, len(keys), figsize=(5 * len(keys), 3.6), dpi=120, squeeze=False)
    for ax, key in zip(axes[0], keys):
        s = np.array([r[key] for r in records])
        choice = choices[key]
        ax.scatter(s[ok], e[ok], s=6, c="tab:green", label=f"{correct} error < 0.1 d")
        ax.scatter(s[~ok], e[~ok], s=6, c="tab:red", label=f"{correct} error >= 0.1 d")
        if choice.get("threshold") is not None:
            ax.axvline(choice["threshold"], color="k", ls="--", lw=1)
            ax.set_title(
                f"{key} >= {choice['threshold']:.2f}: precision "
                f"{100 * choice['precision']:.0f}% of {choice['accepted']}/{choice['n']}",
                fontsize=9,
            )
        else:
            ax.set_title(f"{key}: no threshold meets the bars", fontsize=9)
        ax.set_yscale("log")
        ax.set_xlabel("scorer score" if key == "score" else "depth-agreement confidence")
        ax.set_ylabel(f"{correct} error / diameter")
        ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path)


def write_threshold(
    scorer_path, choices: dict[str, dict], records: list[dict], full_frame: dict | None = None
) -> None:
    """Stores the thresholds (``threshold`` on the score, ``confidence_threshold`` on the
    confidence, ``joint_threshold`` {confidence, score} for both together) and the
    calibration summary in the scorer weights (atomic). ``full_frame`` (the settings of a
    calibration on whole frames, e.g. ``{"sampling": "coarse"}``): the bars are stored as
    ``full_frame_threshold`` = {accept_on: bar} (``score`` and ``confidence``: their
    thresholds; ``joint``: its confidence bar; None where none met the precision), the bar on
    full-frame poses the loop takes when its config leaves ``full_frame_threshold`` unset,
    with the summary in ``full_frame_calibration``; the crop thresholds are left as they are."""
    path = Path(scorer_path)
    state = torch.load(path, map_location="cpu", weights_only=True)
    if full_frame is not None:
        state["full_frame_threshold"] = {
            "score": choices.get("score", {}).get("threshold"),
            "confidence": choices.get("confidence", {}).get("threshold"),
            "joint": choices.get("joint", {}).get("confidence"),
        }
        state["full_frame_calibration"] = {**full_frame, **choices, "records": records}
        atomic_torch_save(state, path)
        return
    if "score" in choices:
        state["threshold"] = choices["score"].get("threshold")
    if "confidence" in choices:
        state["confidence_threshold"] = choices["confidence"].get("threshold")
    if "joint" in choices:
        j = choices["joint"]
        state["joint_threshold"] = (
            {"confidence": j["confidence"], "score": j["score"]}
            if j.get("confidence") is not None
            else None
        )
    state["calibration"] = {**choices, "records": records}
    atomic_torch_save(state, path)
