"""Cross-checks this project's BOP 2024 6D-detection AP (:mod:`ossid.evaluation.bop24`)
against the BOP toolkit's own functions on random cases: ``pose_matching.match_poses_scene``
(greedy matching per image and object) and ``score.calc_pose_detection_scores`` (AP per
object with ignored barely visible GT, ``score.calc_ap``).

The toolkit is not on PyPI; point ``--toolkit`` at a folder holding ``bop_toolkit_lib/``
(a checkout of github.com/thodan/bop_toolkit). Not a test: CI has no network.

    python bench/bop24_crosscheck.py --toolkit /path/to/bop_toolkit --cases 200

Prints one line per disagreement and, last, one JSON line: cases, objects compared, the
largest absolute AP difference.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys

import numpy as np

from ossid.evaluation import ErrorBlock, detection_ap


def random_case(rng):
    """A scene of a few images: per image, GT instances of a few objects (some barely
    visible) and estimates (some of absent objects), with random errors and scores."""
    n_images, objects = int(rng.integers(1, 6)), [1, 2, 3]
    scene_gt, scene_info, errs, ests_info, blocks = {}, {}, [], [], []
    n_targets: dict[int, int] = {}
    est_id = 0
    for im in range(n_images):
        gts = [int(o) for o in rng.choice(objects, int(rng.integers(0, 5)))]
        vis = [float(v) for v in rng.choice([0.05, 0.3, 0.9], len(gts))]
        scene_gt[im] = [{"obj_id": o} for o in gts]
        scene_info[im] = [{"visib_fract": v} for v in vis]
        for o, v in zip(gts, vis):
            if v >= 0.1:
                n_targets[o] = n_targets.get(o, 0) + 1
        for o in objects:
            n_est = int(rng.integers(0, 3))
            if not n_est:
                continue
            mine = [g for g, go in enumerate(gts) if go == o]
            e = rng.uniform(0.0, 0.6, (n_est, len(mine)))
            scores = rng.uniform(0, 1, n_est)
            for a in range(n_est):
                errs.append(
                    {
                        "im_id": im,
                        "obj_id": o,
                        "est_id": est_id + a,
                        "score": float(scores[a]),
                        "errors": {g: [float(e[a, b])] for b, g in enumerate(mine)},
                        "gt_visib_fracts": {g: vis[g] for g in mine},
                    }
                )
                ests_info.append(
                    {"scene_id": 0, "im_id": im, "obj_id": o, "est_id": est_id + a,
                     "score": float(scores[a])}
                )  # fmt: skip
            est_id += n_est
            visible = np.array([vis[g] >= 0.1 for g in mine], bool)
            blocks.append(ErrorBlock(o, scores, e, visible))
    return scene_gt, scene_info, errs, ests_info, blocks, n_targets


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--toolkit", required=True, help="folder holding bop_toolkit_lib/")
    ap.add_argument("--cases", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    sys.path.insert(0, args.toolkit)
    from bop_toolkit_lib import pose_matching, score

    rng = np.random.default_rng(args.seed)
    thresholds = [0.05, 0.2, 0.45]
    worst, compared = 0.0, 0
    for case in range(args.cases):
        scene_gt, scene_info, errs, ests_info, blocks, n_targets = random_case(rng)
        valid = {im: [True] * len(g) for im, g in scene_gt.items()}
        ours = detection_ap(blocks, thresholds, n_targets)
        theirs: dict[int, list[float]] = {}
        for th in thresholds:
            matches = pose_matching.match_poses_scene(0, scene_gt, scene_info, valid, errs, [th], 0)
            with contextlib.redirect_stdout(io.StringIO()):
                res = score.calc_pose_detection_scores(
                    [0], [1, 2, 3], matches, [dict(e) for e in ests_info], 0.1, do_print=False
                )
            for o, s in res["scores"].items():
                if res["num_targets_per_object"][o] > 0:
                    theirs.setdefault(o, []).append(s)
        theirs_mean = {o: float(np.mean(v)) for o, v in theirs.items()}
        if set(theirs_mean) != set(ours):
            print(f"case {case}: objects differ: {sorted(ours)} vs {sorted(theirs_mean)}")
            worst = float("inf")
            continue
        for o in ours:
            d = abs(ours[o] - theirs_mean[o])
            compared += 1
            worst = max(worst, d)
            if d > 1e-9:
                print(f"case {case}: object {o}: ours {ours[o]:.6f}, toolkit {theirs_mean[o]:.6f}")
    print(json.dumps({"cases": args.cases, "objects_compared": compared, "max_abs_diff": worst}))
    return 0 if worst <= 1e-9 else 1


if __name__ == "__main__":
    raise SystemExit(main())
