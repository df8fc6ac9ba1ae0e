"""The pose commands of the ``ossid`` CLI: pretrain-scorer (and the ones built on it)."""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict
from pathlib import Path

from ossid.cli.common import progress_bar
from sim.atomic import atomic_write_text


def _sets(path: Path, root: str, split: str, cfg, label: str) -> list[dict]:
    """Hypothesis sets of a dataset, cached next to the weights (reused only when the data
    and settings are the same)."""

    from ossid.pose import collect_targets, load_targets, save_targets

    stamp = json.dumps({"root": str(Path(root).resolve()), "split": split, "cfg": asdict(cfg)})
    meta = path.with_name(path.name + ".json")
    if path.exists() and meta.exists() and meta.read_text() == stamp:
        print(f"pretrain-scorer: {label} hypotheses from {path}")
        return load_targets(path)
    with progress_bar(f"{label} hypotheses") as progress:
        sets = collect_targets(root, split, cfg, progress)
    save_targets(sets, path)
    atomic_write_text(meta, stamp)  # after the sets: a stamp always has its data
    return sets


def cmd_pretrain_scorer(args) -> int:
    from ossid.pose import ScorerTrainConfig, save_scorer, top1_metrics, train_scorer

    cfg = ScorerTrainConfig(epochs=args.epochs, seed=args.seed, max_targets=args.max_targets)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    train = _sets(out.with_name(out.name + ".train.npz"), args.data, args.split, cfg, "train")
    val = (
        _sets(out.with_name(out.name + ".val.npz"), args.val_data, args.val_split, cfg, "val")
        if args.val_data
        else []
    )
    t_collect = time.perf_counter() - t0
    print(f"pretrain-scorer: {len(train)} training and {len(val)} validation targets")
    if val:
        base = top1_metrics([-_rank(t) for t in val], val)
        print(f"  hypothesis order alone (PPF votes first): {base}")

    def on_epoch(rec):
        print("  " + json.dumps({k: round(v, 4) for k, v in rec.items()}))

    t1 = time.perf_counter()
    model, history = train_scorer(train, val, cfg, on_epoch)
    meta = {
        "command": "ossid " + " ".join(sys.argv[1:]) if sys.argv else "",
        "data": str(args.data),
        "val_data": str(args.val_data),
        "train_config": asdict(cfg),
        "history": history,
        "metrics": history[-1] if history else {},
        "seconds_collect": round(t_collect, 1),
        "seconds_train": round(time.perf_counter() - t1, 1),
        "threshold": None,
        "confidence_threshold": None,
    }
    save_scorer(model, out, meta)
    print(f"wrote {out}")
    return 0


def _rank(t: dict):
    """Scores that reproduce the hypotheses' own order (first = best)."""
    import numpy as np

    return np.arange(len(t["errors"]), dtype=float)


def cmd_estimate_poses(args) -> int:
    from ossid.evaluation import write_results_csv
    from ossid.pose import estimate_dataset, pose_config, summarise_times

    with progress_bar(f"estimate-poses ({args.region})") as progress:
        rows, timing = estimate_dataset(
            args.data,
            args.scorer,
            args.region,
            args.split,
            args.detector,
            pose_config(args.icp, args.full_frame_sampling),
            args.max_images,
            args.templates,
            progress,
        )
    out = Path(args.out)
    write_results_csv(out, rows)
    times = out.with_suffix(".times.json")
    summary = {"median_s": summarise_times(timing), "targets": timing}
    atomic_write_text(times, json.dumps(summary, indent=1))
    med = summary["median_s"]
    print(
        f"{len(rows)} estimates for {len(timing)} targets -> {out}; median per target "
        + ", ".join(f"{k} {1000 * v:.0f} ms" for k, v in med.items() if k != "n_hypotheses")
        + f"; timings -> {times}"
    )
    return 0


def cmd_eval_pose(args) -> int:
    from ossid.evaluation import evaluate_poses

    images = None
    if args.max_images is not None:  # the same first N images as estimate-poses
        from sim.bop import open_bop

        ims = sorted({(t.scene_id, t.im_id) for t in open_bop(args.data, args.split)[0].targets()})
        images = set(ims[: args.max_images])
    res = evaluate_poses(args.data, args.results, args.split, images=images)
    out = Path(args.out)
    atomic_write_text(out, json.dumps(res, indent=1, default=float))
    print(
        f"AR {res['ar']:.1f} (VSD {res['ar_vsd']:.1f}, MSSD {res['ar_mssd']:.1f}, "
        f"MSPD {res['ar_mspd']:.1f}) over {res['num_targets']} targets -> {out}"
    )
    return 0


def _calibration_records(args, data, path):
    from ossid.pose import calibration_records, pose_config

    if path and Path(path).is_file():
        print(f"records read from {path}")
        try:
            recs = json.loads(Path(path).read_text())
        except json.JSONDecodeError as err:
            raise ValueError(f"{path}: not a calibration records JSON ({err})") from None
        if not isinstance(recs, list) or not all(isinstance(r, dict) for r in recs):
            raise ValueError(f"{path}: not a calibration records JSON (expected a list of records)")
        return recs
    with progress_bar(f"calibrate-scorer {data}") as progress:
        recs = calibration_records(
            data,
            args.split,
            args.scorer,
            max_targets=args.max_targets,
            progress=progress,
            region_mode=args.region,
            detector_path=args.detector,
            cfg=pose_config(False, args.full_frame_sampling) if args.region == "full" else None,
        )
    if path:
        atomic_write_text(Path(path), json.dumps(recs, default=float))
    return recs


def cmd_calibrate_scorer(args) -> int:
    from ossid.pose import (
        any_bar_found,
        check_thresholds,
        choose_joint,
        choose_threshold,
        plot_calibration,
        write_threshold,
    )

    recs = _calibration_records(args, args.data, args.records)
    choices = {
        key: choose_threshold(
            recs, args.min_precision, args.max_mean_error_mm, key=key, correct=args.correct
        )
        for key in ("score", "confidence")
    }
    choices["joint"] = choose_joint(
        recs, args.min_precision, args.max_mean_error_mm, correct=args.correct
    )
    if args.check_data:
        check = _calibration_records(args, args.check_data, args.check_records)
        tests = {
            "score": {"score": choices["score"].get("threshold")},
            "confidence": {"confidence": choices["confidence"].get("threshold")},
            "joint": {k: choices["joint"].get(k) for k in ("confidence", "score")},
        }
        for key, thr in tests.items():
            if all(v is None for v in thr.values()):
                continue
            choices[key]["check"] = {
                "data": str(args.check_data),
                **check_thresholds(check, thr, args.correct),
            }
    plot_calibration(recs, choices, Path(args.plot), args.correct)
    full = {"sampling": args.full_frame_sampling} if args.region == "full" else None
    write_threshold(args.scorer, choices, recs, full)
    for choice in choices.values():
        print(f"calibration: {json.dumps(choice)}")
    where = " as full_frame_threshold" if full else ""
    print(f"plot -> {args.plot}; stored in {args.scorer}{where}")
    return 0 if any_bar_found(choices) else 1  # the joint pair alone counts (it is a bar)


def add_pose_commands(sub) -> None:
    c = sub.add_parser("calibrate-scorer", help="choose the scorer's acceptance threshold")
    c.add_argument("--data", required=True, help="validation BOP dataset of pretrain objects")
    c.add_argument("--split", default="train_pbr")
    c.add_argument(
        "--scorer",
        default="weights/scorer_pretrain.pt",
        help="the scorer weights; the chosen bars are stored in this file (to compare "
        "calibrations without changing the shipped weights, give a copy)",
    )
    c.add_argument("--max-targets", type=int)
    c.add_argument("--min-precision", type=float, default=0.9)
    c.add_argument("--max-mean-error-mm", type=float, default=20.0)
    c.add_argument("--plot", default="docs/scorer_calibration.png")
    c.add_argument(
        "--region",
        choices=["gt-box", "detector", "full"],
        default="gt-box",
        help="search inside the visible box x1.2, OSSID's crop from --detector, or the whole "
        "frame (the full-frame poses of OSSID's warm-up and fallbacks)",
    )
    c.add_argument(
        "--full-frame-sampling",
        choices=["equal", "coarse"],
        default="equal",
        help="with --region full: sampled as a crop (equal) or resampled above 5000 points "
        "(coarse)",
    )
    c.add_argument("--detector", help="detector weights for --region detector")
    c.add_argument(
        "--records", help="JSON of the calibration records: read if present, else written"
    )
    c.add_argument(
        "--check-data",
        help="a second validation dataset: the chosen thresholds' precision on it is reported "
        "(choose with a margin, e.g. --min-precision 0.95, and check 0.9 here)",
    )
    c.add_argument("--check-records", help="like --records, for --check-data")
    c.add_argument(
        "--correct",
        choices=["mssd", "translation"],
        default="mssd",
        help="a pose is correct when its MSSD (mssd) or translation error is < 0.1 diameter",
    )
    c.set_defaults(func=cmd_calibrate_scorer)

    e = sub.add_parser("estimate-poses", help="zero-shot poses of a dataset's test targets")
    e.add_argument("--data", required=True)
    e.add_argument("--split", default="test")
    e.add_argument("--scorer", default="weights/scorer_pretrain.pt")
    e.add_argument("--region", default="full", help="full | gt-box | detector")
    e.add_argument("--detector", help="detector weights (--region detector)")
    e.add_argument("--templates", type=int, default=10, help="detector templates per object")
    e.add_argument("--icp", action="store_true", help="refine the best pose with ICP")
    e.add_argument(
        "--full-frame-sampling",
        choices=["equal", "coarse"],
        default="equal",
        help="full frames sampled as a crop (equal) or resampled above 5000 points (coarse)",
    )
    e.add_argument("--max-images", type=int, help="only the first N images")
    e.add_argument("--out", required=True, help="BOP results CSV")
    e.set_defaults(func=cmd_estimate_poses)

    v = sub.add_parser("eval-pose", help="BOP 2019 AR (VSD, MSSD, MSPD) of a results CSV")
    v.add_argument("--data", required=True)
    v.add_argument("--split", default="test")
    v.add_argument("--results", required=True, help="BOP results CSV")
    v.add_argument("--out", required=True, help="JSON with ar, ar_vsd, ar_mssd, ar_mspd")
    v.add_argument(
        "--max-images", type=int, help="score only the first N images (as estimate-poses)"
    )
    v.set_defaults(func=cmd_eval_pose)

    s = sub.add_parser("pretrain-scorer", help="pretrain the pose hypothesis scorer")
    s.add_argument("--data", required=True, help="BOP dataset of pretrain objects (with depth)")
    s.add_argument("--split", default="train_pbr")
    s.add_argument("--val-data", help="validation BOP dataset of pretrain objects")
    s.add_argument("--val-split", default="train_pbr")
    s.add_argument("--out", required=True, help="scorer weights file")
    s.add_argument("--epochs", type=int, default=30)
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--max-targets", type=int, help="use only the first N instances")
    s.set_defaults(func=cmd_pretrain_scorer)
