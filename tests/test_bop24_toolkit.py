"""Optional: this project's BOP 2024 6D-detection AP (:func:`ossid.evaluation.evaluate_pose_detection`)
against the BOP toolkit's own ``scripts/eval_bop24_pose.py`` on a real run, end to end.

Skipped unless ``BOP_TOOLKIT`` names a checkout of github.com/thodan/bop_toolkit (the toolkit
is not on PyPI; its evaluation scripts import numpy, scipy, imageio and pypng)::

    BOP_TOOLKIT=/path/to/bop_toolkit .venv/bin/python -m pytest tests/test_bop24_toolkit.py

A simulated ``ycbv_novel`` stream holds YCB-V's 21 object ids, so it is laid out (symlinks) as
the toolkit's ``ycbv`` dataset, split ``train``, split type ``pbr``: the scene folders as
``train_pbr/``, the models (mm, with ``models_info.json``) as ``models_eval/``, the stream's
``test_targets_bop24.json`` (every image) at the dataset's root. The stream has YCB-V's camera
(640 x 480): the toolkit's MSPD takes the image width from its table of YCB-V (640), ours from
the image, so a stream of another width would differ there by design. The ``ossid`` variant
runs on it in the inventory setting (:func:`ossid.testbed.run_variant`, about a minute), its
``results.csv`` is scored by the toolkit in a subprocess, and the toolkit's MSSD, MSPD and BOP
2024 figures, per object and overall, and its targets per object must equal ours: within
1e-6 in AP as a fraction (the same formulas in float64; only rounding separates them).
Outcome and a known difference on other inputs: ``docs/results/bop24_toolkit_check/``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ossid.evaluation import (
    DETECTION_MSPD_THRESHOLDS,
    DETECTION_MSSD_THRESHOLDS,
    VISIB_GT_MIN,
    evaluate_pose_detection,
)

TOLERANCE = 1e-6  # AP as a fraction
#: the toolkit's modules its evaluation scripts import (eval_bop24_pose, eval_calc_errors,
#: eval_calc_scores); the renderers are imported only for VSD
TOOLKIT_MODULES = (
    "config",
    "inout",
    "misc",
    "dataset_params",
    "pose_error",
    "pose_matching",
    "score",
)
#: the results file's name, as bop_toolkit_lib.inout.parse_result_filename reads it:
#: METHOD_DATASET-SPLIT-SPLITTYPE (no underscore in the method)
RESULT_NAME = "ossidsim_ycbv-train-pbr"
#: the stream: the tiny scene (a distractor, no sensor noise) with YCB-V's camera and 5 objects
#: dropped; seed 1 keeps 4 on the table, the bowl (obj 13, a continuous symmetry) among them,
#: and has instances less than 10% visible (ignored GT)
CAMERA_KEYS = {"camera.width", "camera.height", "camera.fx", "camera.fy", "camera.cx", "camera.cy"}
SEED, FRAMES, OBJECTS = 1, 3, "objects.count=[5, 5]"
#: the run: the tiny adapt settings in the inventory setting (as BOP 2024 scores it: every object of the
#: inventory queried in every frame)
TARGETS = "targets=inventory"


def stream_overrides() -> list[str]:
    """The scene overrides of the check's stream (:data:`SEED`, :data:`FRAMES`)."""
    from ossid.testbed import TINY

    keys = CAMERA_KEYS | {"objects.count"}
    return [o for o in TINY if o.split("=", 1)[0] not in keys] + [OBJECTS]


def run_overrides() -> list[str]:
    from ossid.testbed import TINY_ADAPT

    return [*TINY_ADAPT, TARGETS]


def toolkit_root() -> Path:
    """The checkout ``BOP_TOOLKIT`` names; skips the test when it is unset or not one."""
    value = os.environ.get("BOP_TOOLKIT")
    if not value:
        pytest.skip("set BOP_TOOLKIT to a checkout of github.com/thodan/bop_toolkit")
    root = Path(value).expanduser().resolve()
    script = root / "scripts" / "eval_bop24_pose.py"
    if not (script.is_file() and (root / "bop_toolkit_lib" / "score.py").is_file()):
        pytest.skip(f"BOP_TOOLKIT={value}: no scripts/eval_bop24_pose.py and bop_toolkit_lib/")
    return root


def toolkit_env(toolkit: Path, bop: Path, results: Path, evals: Path) -> dict[str, str]:
    """The scripts' environment: the toolkit importable, this interpreter first on PATH (the
    script starts its steps as ``python``), the paths of bop_toolkit_lib/config.py (the steps
    read the datasets' path from there only), one worker (with more, a failing scoring step in
    the toolkit's pool would go unnoticed)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(toolkit), env.get("PYTHONPATH")) if p)
    env["PATH"] = os.pathsep.join((str(Path(sys.executable).parent), env.get("PATH", "")))
    env.update(
        BOP_PATH=str(bop),
        BOP_RESULTS_PATH=str(results),
        BOP_EVAL_PATH=str(evals),
        BOP_NUM_WORKERS="1",
        MPLBACKEND="Agg",
    )
    return env


def missing_import(toolkit: Path) -> str | None:
    """The import error's last line when the toolkit's evaluation needs a package not
    installed here (None when it imports; an AssertionError on any other failure)."""
    imports = "; ".join(f"import bop_toolkit_lib.{m}" for m in TOOLKIT_MODULES)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(toolkit), env.get("PYTHONPATH")) if p)
    proc = subprocess.run(
        [sys.executable, "-c", imports], env=env, capture_output=True, text=True, timeout=120
    )
    if proc.returncode == 0:
        return None
    last = (proc.stderr.strip().splitlines() or ["?"])[-1]
    if "ModuleNotFoundError" in last or "ImportError" in last:
        return last
    raise AssertionError(f"importing the BOP toolkit failed:\n{proc.stderr}")


def lay_out_as_ycbv(data_root: Path, bop: Path) -> Path:
    """A BOP folder of ours (split ``test``) as the toolkit's ``ycbv`` ``train_pbr``."""
    ds = bop / "ycbv"
    (ds / "train_pbr").mkdir(parents=True)
    (ds / "models_eval").symlink_to(data_root / "models", target_is_directory=True)
    for scene in sorted((data_root / "test").iterdir()):
        (ds / "train_pbr" / scene.name).symlink_to(scene, target_is_directory=True)
    shutil.copy(data_root / "test_targets_bop24.json", ds / "test_targets_bop24.json")
    return ds


def _scores(error_dir: Path, th: float) -> dict:
    return json.loads(
        (error_dir / f"scores_th={th:.3f}_min-visib={VISIB_GT_MIN:.3f}.json").read_text()
    )


def toolkit_per_object(error_dir: Path, thresholds) -> dict[int, float]:
    """Per object with targets, the mean AP (fraction) over ``thresholds`` from the toolkit's
    ``scores_th=..._min-visib=0.100.json`` files (what its final mAP averages)."""
    per: dict[int, list[float]] = {}
    for th in thresholds:
        s = _scores(error_dir, th)
        for obj, n in s["num_targets_per_object"].items():
            if n > 0:
                per.setdefault(int(obj), []).append(s["scores"][obj])
    return {o: float(np.mean(v)) for o, v in sorted(per.items())}


def score_with_toolkit(toolkit: Path, data_root: Path, csv: Path, work: Path) -> dict:
    """Scores ``csv`` on ``data_root`` with the toolkit's ``scripts/eval_bop24_pose.py`` in
    ``work``: its ``scores_bop24.json`` (``bop24``), per object AP over the MSSD and the
    MSPD thresholds (``mssd``, ``mspd``) and the targets per object (``targets``)."""
    bop, results, evals = work / "bop", work / "results", work / "eval"
    lay_out_as_ycbv(data_root, bop)
    results.mkdir(parents=True)
    shutil.copy(csv, results / f"{RESULT_NAME}.csv")
    cmd = [
        sys.executable,
        str(toolkit / "scripts" / "eval_bop24_pose.py"),
        f"--result_filenames={RESULT_NAME}.csv",
        f"--results_path={results}",
        f"--eval_path={evals}",
        "--num_workers=1",
    ]
    env = toolkit_env(toolkit, bop, results, evals)
    proc = subprocess.run(cmd, env=env, cwd=work, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-4000:]
    out = evals / RESULT_NAME
    n = _scores(out / "error=mssd_ntop=0", DETECTION_MSSD_THRESHOLDS[0])["num_targets_per_object"]
    return {
        "bop24": json.loads((out / "scores_bop24.json").read_text()),
        "mssd": toolkit_per_object(out / "error=mssd_ntop=0", DETECTION_MSSD_THRESHOLDS),
        "mspd": toolkit_per_object(out / "error=mspd_ntop=0", DETECTION_MSPD_THRESHOLDS),
        "targets": {int(o): int(k) for o, k in n.items() if k > 0},
    }


@pytest.mark.slow
def test_bop24_ap_equals_the_toolkits_on_a_real_run(ossid_stream_factory, tmp_path):
    from ossid.testbed import run_variant

    toolkit = toolkit_root()
    missing = missing_import(toolkit)
    if missing:
        pytest.skip(f"the BOP toolkit's evaluation needs a package not installed: {missing}")

    stream = ossid_stream_factory(seed=SEED, frames=FRAMES, overrides=stream_overrides())
    assert stream.frames[0].rgb.shape[:2] == (480, 640)  # the toolkit's YCB-V image size
    run = run_variant(stream, "ossid", run_overrides(), out=tmp_path / "run")
    csv = run.out / "results.csv"
    ours = evaluate_pose_detection(stream.root, csv)
    assert ours["num_estimates"] > 0 and ours["num_targets"] > 0
    assert run.metrics["pose_det_ap"] == pytest.approx(ours["map"], abs=1e-9)

    theirs = score_with_toolkit(toolkit, stream.root, csv, tmp_path / "toolkit")
    report = {
        "toolkit": {
            k: theirs["bop24"][k] for k in ("bop24_mAP", "bop24_mAP_mssd", "bop24_mAP_mspd")
        },
        "ours": {k: ours[k] / 100.0 for k in ("map", "map_mssd", "map_mspd")},
        "per_object_toolkit": {o: (theirs["mssd"][o], theirs["mspd"][o]) for o in theirs["mssd"]},
        "estimates": ours["num_estimates"],
        "targets": ours["num_targets"],
    }
    print(json.dumps(report))  # noqa: T201 (the figures of docs/results/bop24_toolkit_check)
    assert theirs["targets"] == {o: v["targets"] for o, v in ours["per_object"].items()}
    for o, v in ours["per_object"].items():
        assert theirs["mssd"][o] == pytest.approx(v["mssd"] / 100.0, abs=TOLERANCE), o
        assert theirs["mspd"][o] == pytest.approx(v["mspd"] / 100.0, abs=TOLERANCE), o
    bop24 = theirs["bop24"]
    assert bop24["bop24_mAP_mssd"] == pytest.approx(ours["map_mssd"] / 100.0, abs=TOLERANCE)
    assert bop24["bop24_mAP_mspd"] == pytest.approx(ours["map_mspd"] / 100.0, abs=TOLERANCE)
    assert bop24["bop24_mAP"] == pytest.approx(ours["map"] / 100.0, abs=TOLERANCE)
