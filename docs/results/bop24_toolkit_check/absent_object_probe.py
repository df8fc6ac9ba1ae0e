"""Probe of the one difference found between ``ossid.evaluation.evaluate_pose_detection`` and
the BOP toolkit's ``scripts/eval_bop24_pose.py``: an estimate of an object that is not in the
image's ground truth (``scene_gt.json``) but is elsewhere in the data.

Makes the stream and the run of ``tests/test_bop24_toolkit.py`` (same seed and settings), copies
the stream, deletes object OBJ from image IM's ``scene_gt.json`` (and its ``scene_gt_info.json``
entry), so that the run's estimate of OBJ in IM is of an object absent from that image, and
scores the same results CSV with both::

    BOP_TOOLKIT=/path/to/bop_toolkit .venv/bin/python \\
        docs/results/bop24_toolkit_check/absent_object_probe.py [--drop 2:4] [--out DIR]

Prints the figures (AP fractions) of both, per object and overall, and a JSON line last.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO))

from ossid.evaluation import evaluate_pose_detection  # noqa: E402
from ossid.testbed import make_stream, run_variant  # noqa: E402
from tests.test_bop24_toolkit import (  # noqa: E402
    FRAMES,
    SEED,
    missing_import,
    run_overrides,
    score_with_toolkit,
    stream_overrides,
)


def drop_instances(scene_dir: Path, im_id: int, obj_id: int) -> int:
    """Deletes ``obj_id``'s instances from image ``im_id``'s ground truth; how many."""
    gt = json.loads((scene_dir / "scene_gt.json").read_text())
    info = json.loads((scene_dir / "scene_gt_info.json").read_text())
    key = str(im_id)
    keep = [k for k, g in enumerate(gt[key]) if g["obj_id"] != obj_id]
    dropped = len(gt[key]) - len(keep)
    gt[key] = [gt[key][k] for k in keep]
    info[key] = [info[key][k] for k in keep]
    (scene_dir / "scene_gt.json").write_text(json.dumps(gt))
    (scene_dir / "scene_gt_info.json").write_text(json.dumps(info))
    return dropped


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--drop", default="2:4", help="IM:OBJ, the image and object (scene 0)")
    ap.add_argument("--out", type=Path, help="working folder (default: a temporary one)")
    args = ap.parse_args()
    toolkit = Path(os.environ.get("BOP_TOOLKIT", "")).expanduser()
    if not (toolkit / "scripts" / "eval_bop24_pose.py").is_file():
        raise SystemExit("set BOP_TOOLKIT to a checkout of github.com/thodan/bop_toolkit")
    missing = missing_import(toolkit)
    if missing:
        raise SystemExit(f"the BOP toolkit's evaluation needs a package not installed: {missing}")
    im_id, obj_id = (int(x) for x in args.drop.split(":"))
    work = args.out or Path(tempfile.mkdtemp(prefix="bop24_probe_"))
    stream = make_stream(None, SEED, 1, FRAMES, stream_overrides(), root=work / "stream")
    run = run_variant(stream, "ossid", run_overrides(), out=work / "run")
    csv = run.out / "results.csv"
    figures = {}
    for case in ("as is", "dropped"):
        data = work / case.replace(" ", "_") / "data"
        shutil.copytree(stream.root, data, symlinks=True)
        if case == "dropped":
            n = drop_instances(data / "test" / "000000", im_id, obj_id)
            if not n:
                raise SystemExit(f"object {obj_id} is not in image {im_id}'s ground truth")
        ours = evaluate_pose_detection(data, csv)
        theirs = score_with_toolkit(toolkit, data, csv, data.parent / "toolkit")
        figures[case] = {
            "ours": {
                "map": ours["map"] / 100.0,
                "map_mssd": ours["map_mssd"] / 100.0,
                "map_mspd": ours["map_mspd"] / 100.0,
                "per_object": {
                    o: (v["mssd"] / 100.0, v["mspd"] / 100.0) for o, v in ours["per_object"].items()
                },
            },
            "toolkit": {
                "map": theirs["bop24"]["bop24_mAP"],
                "map_mssd": theirs["bop24"]["bop24_mAP_mssd"],
                "map_mspd": theirs["bop24"]["bop24_mAP_mspd"],
                "per_object": {o: (theirs["mssd"][o], theirs["mspd"][o]) for o in theirs["mssd"]},
            },
        }
        for who in ("ours", "toolkit"):
            f = figures[case][who]
            per = ", ".join(f"{o}: {a:.4f} / {b:.4f}" for o, (a, b) in f["per_object"].items())
            print(  # noqa: T201
                f"{case:8s} {who:8s} BOP24 {f['map']:.6f} (MSSD {f['map_mssd']:.6f}, MSPD"
                f" {f['map_mspd']:.6f}); per object MSSD / MSPD {per}"
            )
    print(json.dumps({"drop": args.drop, "work": str(work), "figures": figures}))  # noqa: T201
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
