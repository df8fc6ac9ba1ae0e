"""The pose commands of the ``ossid`` CLI: pretrain-scorer (and the ones built on it)."""

from __future__ import annotations

import json
import sys
import time
from dataclasses import asdict
from pathlib import Path


def _sets(path: Path, root: str, split: str, cfg, label: str) -> list[dict]:
    """Hypothesis sets of a dataset, cached next to the weights (reused only when the data
    and settings are the same)."""
    from tqdm import tqdm

    from ossid.pose_pretrain import collect_targets, load_targets, save_targets

    stamp = json.dumps({"root": str(Path(root).resolve()), "split": split, "cfg": asdict(cfg)})
    meta = path.with_name(path.name + ".json")
    if path.exists() and meta.exists() and meta.read_text() == stamp:
        print(f"pretrain-scorer: {label} hypotheses from {path}")
        return load_targets(path)
    bar = tqdm(desc=f"{label} hypotheses", unit="target")

    def progress(done, total):
        bar.total = total
        bar.update(done - bar.n)

    sets = collect_targets(root, split, cfg, progress)
    bar.close()
    save_targets(sets, path)
    meta.write_text(stamp)
    return sets


def cmd_pretrain_scorer(args) -> int:
    from ossid.pose_pretrain import ScorerTrainConfig, save_scorer, top1_metrics, train_scorer

    cfg = ScorerTrainConfig(epochs=args.epochs, seed=args.seed, max_targets=args.max_targets)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    try:
        train = _sets(out.with_name(out.name + ".train.npz"), args.data, args.split, cfg, "train")
        val = (
            _sets(out.with_name(out.name + ".val.npz"), args.val_data, args.val_split, cfg, "val")
            if args.val_data
            else []
        )
    except (ValueError, FileNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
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
    }
    save_scorer(model, out, meta)
    print(f"wrote {out}")
    return 0


def _rank(t: dict):
    """Scores that reproduce the hypotheses' own order (first = best)."""
    import numpy as np

    return np.arange(len(t["errors"]), dtype=float)


def add_pose_commands(sub) -> None:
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
