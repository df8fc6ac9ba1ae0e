"""PPF voting, the compiled kernel before and after (issue 48, item 2), on ground-truth boxes.

One process: the dataset's targets estimated inside their ground-truth boxes (``gt-box``,
as ``bench/pose_crop_speedup.py``) three times, each giving BOP AR: ``v1`` (the first
compiled kernel, ``vote(backend="numba-v1")``, every scene point a reference point: the
settings before), ``new_all_refs`` (today's kernel, every scene point a reference point) and
``new`` (today's kernel and settings: the table plane's points no reference points,
``HypothesisConfig.table_ref_margin_m``). Every ``vote`` call's inputs (model table,
downsampled scene crop, reference mask) are recorded, and each target's voting is then
timed in all three ways alternately on the same scene points (``--reps`` runs each, the
median per target). Reported: median ms per target of each and the ratios to ``v1`` (of the
medians, and the median of per-target ratios), AR of each, the frame plane fit's median ms,
and the bin-flip rate of the kernel (``v1`` against ``new_all_refs`` on the same inputs:
reference points whose best accumulator cell or votes differ).

``--caps 16,32,128,0``: also AR and voting ms with the model's buckets capped at these many
pairs per key (0: no cap; shipped: 64), and how the pairs spread over the keys.
``--table-margins 0.005,0.01``: also AR and ms with the points within that distance (m) of
the frame's support plane, or behind it, dropped from voting altogether;
``--table-ref-margins 0.005,0.02``: with other margins of ``table_ref_margin_m``.

    PYOPENGL_PLATFORM=egl python bench/ppf_vote.py --data DIR
        [--scorer weights/scorer_pretrain.pt] [--max-images 12] [--reps 7]
        [--caps 16,32,128,0] [--table-margins 0.005,0.01] [--table-ref-margins 0.005,0.02]

Prints a JSON line with the main result before the optional runs, and one JSON line last
with everything.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import statistics
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numba
import numpy as np
import torch

import ossid.pose.estimator as estimator_mod
import ossid.pose.hypotheses as hypotheses
import ossid.pose.ppf as ppf
from ossid.evaluation import evaluate_poses, write_results_csv
from ossid.pose import estimate_dataset, pose_config

_ORIG_VOTE = ppf.vote
_ORIG_BUILD = ppf.build_model
_ORIG_GENERATE = estimator_mod.generate_hypotheses


class Setting:
    """What the patched ``vote`` does: its backend, the inputs it records, and the support
    plane margin within which scene points are dropped from voting (None: none dropped)."""

    backend = "numba"
    record: list | None = None
    margin: float | None = None
    plane = None
    dropped: list = []
    timing: list = []


def patched_vote(model, scene_pts, scene_normals, ref_stride=5, ref_keep=None, **kw):
    if Setting.margin is not None and Setting.plane is not None:
        keep = Setting.plane.signed_distance_m(scene_pts) > Setting.margin
        Setting.dropped.append(1 - keep.mean())
        scene_pts, scene_normals = scene_pts[keep], scene_normals[keep]
    if Setting.record is not None:
        Setting.record.append((model, scene_pts.copy(), scene_normals.copy(), ref_stride, ref_keep))
    return _ORIG_VOTE(
        model, scene_pts, scene_normals, ref_stride, backend=Setting.backend, ref_keep=ref_keep
    )


def patched_generate(rgb, depth_m, K, *args, **kw):
    if Setting.margin is not None:  # the frame's plane, as the estimator's
        d = np.where(np.isfinite(depth_m), depth_m, 0.0)
        Setting.plane = hypotheses._frame_support_plane(d, np.asarray(K, np.float64))
    return _ORIG_GENERATE(rgb, depth_m, K, *args, **kw)


def config(table_ref_margin_m: float | None):
    cfg = pose_config(False)
    return replace(cfg, hypotheses=replace(cfg.hypotheses, table_ref_margin_m=table_ref_margin_m))


def run_ar(args, tmp: Path, name: str, cfg) -> float:
    rows, timing = estimate_dataset(
        args.data, args.scorer, "gt-box", args.split, None, cfg, args.max_images
    )
    Setting.timing = timing
    csv = tmp / f"{name}.csv"
    write_results_csv(csv, rows)
    ims = sorted({(r.scene_id, r.im_id) for r in rows})
    return round(evaluate_poses(args.data, csv, args.split, images=set(ims))["ar"], 1)


def time_votes(variants: dict, reps: int) -> dict:
    """Each variant's ms per target: ``variants`` name -> (backend, calls), the calls of all
    variants target by target, timed alternately (``reps`` runs each, the median)."""
    per: dict = {name: [] for name in variants}
    n = len(next(iter(variants.values()))[1])
    for k in range(n):
        t: dict = {name: [] for name in variants}
        for _ in range(reps):
            for name, (backend, calls) in variants.items():
                model, pts, nrm, stride, keep = calls[k]
                t0 = time.perf_counter()
                _ORIG_VOTE(model, pts, nrm, stride, backend=backend, ref_keep=keep)
                t[name].append(1000 * (time.perf_counter() - t0))
        for name in variants:
            per[name].append(statistics.median(t[name]))
    return per


def median_ms(ms: list) -> float:
    return round(statistics.median(ms), 2)


def bucket_stats(model) -> dict:
    """How the model's (uncapped) ordered pairs spread over the keys."""
    full = _ORIG_BUILD(
        model.points, model.normals, model.diameter, model.dist_step, model.n_angle, 10**9
    )
    _, counts = np.unique(full.keys, return_counts=True)
    return {
        "pairs": int(counts.sum()),
        "keys": len(counts),
        "max_per_key": int(counts.max()),
        "kept_at_64": round(float(np.minimum(counts, 64).sum() / counts.sum()), 3),
        "keys_over_64": int((counts > 64).sum()),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--data", required=True)
    ap.add_argument("--split", default="test")
    ap.add_argument("--scorer", default="weights/scorer_pretrain.pt")
    ap.add_argument("--max-images", type=int, default=12)
    ap.add_argument("--reps", type=int, default=7)
    ap.add_argument("--caps", default="", help="bucket caps to try (0: none; shipped 64)")
    ap.add_argument("--table-margins", default="", help="support-plane margins (m) to try")
    ap.add_argument("--table-ref-margins", default="", help="other table_ref_margin_m (m) to try")
    args = ap.parse_args()
    torch.set_num_threads(2)
    ppf.vote = patched_vote
    estimator_mod.generate_hypotheses = patched_generate
    res: dict = {
        "machine": f"{platform.node()} {platform.machine()} {os.cpu_count()} cores",
        "numba_threads": numba.get_num_threads(),
    }
    shipped = hypotheses.HypothesisConfig().table_ref_margin_m
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        calls: dict = {"v1": [], "new_all_refs": [], "new": []}
        for name, backend, margin in (
            ("v1", "numba-v1", None),
            ("new_all_refs", "numba", None),
            ("new", "numba", shipped),
        ):
            Setting.backend, Setting.record = backend, calls[name]
            res[f"ar_{name}"] = run_ar(args, tmp, name, config(margin))
        Setting.record = None
        plane_ms = [1000 * r["support_plane"] for r in Setting.timing if "support_plane" in r]
        res["support_plane_ms_median_per_target"] = round(statistics.median(plane_ms), 2)
        res["support_plane_ms_max"] = round(max(plane_ms), 1)  # a frame's first target
        base = calls["v1"]
        res["targets"] = len(base)
        res["scene_points_median"] = int(statistics.median(len(c[1]) for c in base))
        for c in base[:1]:  # compile outside the timing
            for b in ("numba-v1", "numba"):
                _ORIG_VOTE(*c[:4], backend=b)
        variants = {
            "v1": ("numba-v1", base),
            "new_all_refs": ("numba", base),
            "new": ("numba", calls["new"]),
        }
        per = time_votes(variants, args.reps)
        for name in variants:
            res[f"vote_ms_{name}"] = median_ms(per[name])
            res[f"vote_ms_{name}_total"] = round(sum(per[name]), 1)
        for name in ("new_all_refs", "new"):
            res[f"ratio_{name}"] = round(res["vote_ms_v1"] / res[f"vote_ms_{name}"], 2)
            ratios = [a / b for a, b in zip(per["v1"], per[name], strict=True)]
            res[f"median_ratio_{name}"] = round(statistics.median(ratios), 2)
        same, n_refs, dv = 0, 0, 0.0
        for model, pts, nrm, stride, _ in base:
            P1, V1 = _ORIG_VOTE(model, pts, nrm, stride, backend="numba-v1")
            P2, V2 = _ORIG_VOTE(model, pts, nrm, stride, backend="numba")
            same += int(((np.abs(P1 - P2).max(axis=(1, 2)) < 1e-9) & (V1 == V2)).sum())
            n_refs += len(V1)
            dv = max(dv, float(np.abs(V1 - V2).max(initial=0)))
        res["refs"] = n_refs
        res["best_cell_same_share"] = round(same / max(n_refs, 1), 5)
        res["max_vote_diff"] = dv
        models = {id(c[0]): c[0] for c in base}
        res["buckets"] = {str(i): bucket_stats(m) for i, m in enumerate(models.values())}
        print(json.dumps(res), flush=True)  # the main result, before the optional runs
        for cap in filter(None, args.caps.split(",")):
            cap_n = int(cap) or 10**9
            ppf.build_model = functools.partial(_ORIG_BUILD, max_bucket=cap_n)
            res[f"cap{cap}_ar"] = run_ar(args, tmp, f"cap{cap}", config(shipped))
            ppf.build_model = _ORIG_BUILD
            capped = {
                id(m): _ORIG_BUILD(m.points, m.normals, m.diameter, m.dist_step, m.n_angle, cap_n)
                for m in {id(c[0]): c[0] for c in calls["new"]}.values()
            }
            capped_calls = [(capped[id(c[0])], *c[1:]) for c in calls["new"]]
            ms = time_votes({"64": ("numba", calls["new"]), "cap": ("numba", capped_calls)}, 3)
            res[f"cap{cap}_vote_ms"] = median_ms(ms["cap"])
            res[f"cap{cap}_vote_ms_cap64_beside"] = median_ms(ms["64"])
        for margin in filter(None, args.table_margins.split(",")):
            Setting.margin, Setting.dropped = float(margin), []
            rec: list = []
            Setting.record = rec
            res[f"table_drop{margin}_ar"] = run_ar(args, tmp, f"drop{margin}", config(None))
            Setting.margin, Setting.record = None, None
            res[f"table_drop{margin}_dropped_share"] = round(float(np.median(Setting.dropped)), 3)
            if len(rec) == len(base):  # else a target without a vote call: no pairing
                ms = time_votes({"all": ("numba", base), "cut": ("numba", rec)}, 3)
                res[f"table_drop{margin}_vote_ms"] = median_ms(ms["cut"])
                res[f"table_drop{margin}_vote_ms_all_beside"] = median_ms(ms["all"])
        for margin in filter(None, args.table_ref_margins.split(",")):
            rec = []
            Setting.record = rec
            res[f"table_refs{margin}_ar"] = run_ar(
                args, tmp, f"refs{margin}", config(float(margin))
            )
            Setting.record = None
            if len(rec) == len(base):
                ms = time_votes({"all": ("numba", base), "cut": ("numba", rec)}, 3)
                res[f"table_refs{margin}_vote_ms"] = median_ms(ms["cut"])
                res[f"table_refs{margin}_vote_ms_all_beside"] = median_ms(ms["all"])
    print(json.dumps(res))


if __name__ == "__main__":
    main()
