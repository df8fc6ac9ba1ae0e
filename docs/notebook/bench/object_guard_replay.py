"""Replays the object guard (``adapt.min_object_labels``) on finished experiments, and lists
per object how OSSID and the oracle moved against the pretrained detector.

The pretrained detector's output on a target is the baseline run's record of that target
(same stream, weights never finetuned), so the guard's detection half replays exactly: an
OSSID (or oracle) target whose object had fewer than N trained labels takes the baseline's
record. A label counts as trained for the targets after the round that followed it (labels
made in round period r train in the round that ends it), as the loop counts them with the
gate off. Not replayed: the pose region the pretrained box would have given, hence the
later labels.

    python bench/object_guard_replay.py runs/exp_demo_dev3 runs/exp_demo_dev2 [...] \
        [--n 0,1,3,5]

Reads each experiment's ``runs/<stream>/{baseline,ossid,oracle}-*/records.json`` and
``data/<stream>``; runs made with the guard or the round gate on are left out (the replay
is of the plain loop), and a run folder found in two experiments counts once. Prints a line
per run, the per-object table by OSSID's label count and a JSON line last.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ossid.experiment import detection_metrics
from ossid.online import GroundTruthStore

BUCKETS = ((0, 0), (1, 4), (5, 10), (11, 20), (21, None))


def records(run: Path) -> list[SimpleNamespace]:
    return [SimpleNamespace(**r) for r in json.loads((run / "records.json").read_text())]


def plain_records(run: Path) -> list[SimpleNamespace] | None:
    """The records of a finished run of the plain loop (neither the round gate nor the guard
    on); None for any other run."""
    if not (run / "records.json").is_file() or not (run / "rounds.json").is_file():
        return None
    if any("gate" in r for r in json.loads((run / "rounds.json").read_text())):
        return None
    recs = json.loads((run / "records.json").read_text())
    if any(r.get("pretrained_detector") for r in recs):
        return None
    return [SimpleNamespace(**r) for r in recs]


def plain(run: Path) -> bool:
    """Whether ``run`` is a finished run of the plain loop."""
    return plain_records(run) is not None


def trained_before(recs) -> list[int]:
    """Per record: how many labels of its object were made before its round period began."""
    made: dict[tuple[int, int], int] = {}  # (object, round) -> labels made in that period
    for r in recs:
        if r.labelled:
            made[(r.obj_id, r.round)] = made.get((r.obj_id, r.round), 0) + 1
    out = []
    for r in recs:
        out.append(sum(n for (o, rnd), n in made.items() if o == r.obj_id and rnd < r.round))
    return out


def replay(recs, counts, base_by_target, gt, n: int) -> float:
    """mAP of ``recs`` with the baseline's record for each target whose object had fewer
    than ``n`` trained labels (``counts``: :func:`trained_before` of ``recs``)."""
    mixed = [
        r if c >= n else base_by_target[(r.scene_id, r.im_id, r.obj_id)]
        for r, c in zip(recs, counts)
    ]
    return detection_metrics(mixed, gt)["map50"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("experiments", nargs="+", help="experiment output folders")
    ap.add_argument("--n", default="0,1,3,5,8,12,16,24,32", help="guard settings to replay")
    args = ap.parse_args()
    try:
        ns = [int(v) for v in args.n.split(",")]
    except ValueError:
        ap.error(f"--n {args.n!r}: comma-separated label counts, e.g. 0,1,3")
    for exp in args.experiments:
        if not Path(exp, "runs").is_dir():
            ap.error(f"{exp}: not an experiment output folder (no runs/)")
    rows, objects, seen = [], [], set()
    for exp in args.experiments:
        for stream in sorted(Path(exp, "runs").iterdir()):
            data = Path(exp, "data", stream.name)
            base = sorted(p for p in stream.glob("baseline-*") if (p / "records.json").is_file())
            if not base or not data.is_dir():
                continue
            gt = GroundTruthStore(data, "test")
            b = records(base[0])
            by_target = {(r.scene_id, r.im_id, r.obj_id): r for r in b}
            b_metrics = detection_metrics(b, gt)
            b_obj, b_map = b_metrics["per_object"], b_metrics["map50"]
            oracle_obj = {}
            for run in sorted(stream.glob("oracle-*")):
                recs = None if run.name in seen else plain_records(run)
                if recs is not None:
                    seen.add(run.name)
                    oracle_obj = detection_metrics(recs, gt)["per_object"]
                    rows.append(row(exp, stream, run, "oracle", recs, by_target, gt, ns, b_map))
            for run in sorted(stream.glob("ossid-*")):
                recs = None if run.name in seen else plain_records(run)
                if recs is None:
                    continue
                seen.add(run.name)
                rows.append(row(exp, stream, run, "ossid", recs, by_target, gt, ns, b_map))
                per = detection_metrics(recs, gt)["per_object"]
                for o, ap_b in b_obj.items():
                    objects.append(
                        {
                            "run": f"{stream.name}/{run.name}",
                            "obj_id": int(o),
                            "labels": sum(r.labelled for r in recs if r.obj_id == o),
                            "pretrained": ap_b,
                            "ossid": per.get(o),
                            "oracle": oracle_obj.get(o),
                        }
                    )
    for v in ("ossid", "oracle"):
        sel = [r for r in rows if r["variant"] == v]
        if sel:
            means = "  ".join(
                f"N={n}: {np.mean([r['gain'][str(n)] for r in sel]):+.1f}" for n in ns
            )
            print(f"{v}, {len(sel)} runs, mean gain over the pretrained detector: {means}")
    print("OSSID labels of the object | objects | OSSID - pretrained AP | oracle - pretrained AP")
    table = []
    for lo, hi in BUCKETS:
        sel = [o for o in objects if o["labels"] >= lo and (hi is None or o["labels"] <= hi)]
        with_oracle = [o for o in sel if o["oracle"] is not None]
        if not sel:
            continue
        d = float(np.mean([o["ossid"] - o["pretrained"] for o in sel]))
        d_or = (
            float(np.mean([o["oracle"] - o["pretrained"] for o in with_oracle]))
            if with_oracle
            else None
        )
        name = f"{lo}-{hi}" if hi is not None else f">{lo - 1}"
        table.append({"labels": name, "objects": len(sel), "ossid": d, "oracle": d_or})
        print(f"{name:>6} | {len(sel):3d} | {d:+6.1f} | {'-' if d_or is None else f'{d_or:+6.1f}'}")
    print(json.dumps({"n": ns, "runs": rows, "per_object": table}))


def row(exp, stream, run, variant, recs, by_target, gt, ns, b: float) -> dict:
    """One run's replayed gain over the pretrained detector (mAP ``b``) per guard setting."""
    counts = trained_before(recs)
    gain = {str(n): replay(recs, counts, by_target, gt, n) - b for n in ns}
    print(
        f"{Path(exp).name} {stream.name[-6:]} {run.name} pretrained {b:5.1f} "
        + " ".join(f"N={n}:{gain[str(n)]:+5.1f}" for n in ns)
    )
    return {
        "experiment": str(exp),
        "run": f"{stream.name}/{run.name}",
        "variant": variant,
        "pretrained": b,
        "gain": gain,
    }


if __name__ == "__main__":
    main()
