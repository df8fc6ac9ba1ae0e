"""A malformed-dataset fuzzer: seeded mutations of a tiny valid BOP dataset (a file deleted,
truncated or garbled, a JSON value of the wrong type, a key dropped, NaN or negative numbers,
an image of the wrong size or dtype, a scene folder misnamed); every read of the result either
succeeds or raises :class:`sim.bop.BopFormatError` naming a file of the dataset, never another
exception."""

from __future__ import annotations

import json
import math
import os
import shutil
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest

from ossid.evaluation import ResultRow, ResultsFormatError, evaluate_poses, write_results_csv
from sim.bop import (
    BopFormatError,
    model_names,
    open_bop,
    write_camera_json,
    write_models,
    write_split_index,
)
from tests.test_bop import DEPTH_SCALE, H, K, W, box_model, make_frame, write_scene

# more: OSSID_FUZZ_SEED=1 OSSID_FUZZ_N=2000 pytest tests/test_fuzz_bop.py
N_MUTATIONS = int(os.environ.get("OSSID_FUZZ_N", 240))
SEED = int(os.environ.get("OSSID_FUZZ_SEED", 2026))
EVAL_EVERY = 4  # eval-pose (0.5 s a run) and adapt's reads on every 4th mutated dataset


@pytest.fixture(scope="module")
def valid(tmp_path_factory):
    root = tmp_path_factory.mktemp("fuzz") / "valid"
    for scene_id, frames in {1: [make_frame(0), make_frame(3)], 2: [make_frame(1, seed=7)]}.items():
        write_scene(root / "test" / f"{scene_id:06d}", frames)
    banana = replace(box_model(), obj_id=10, name="011_banana")
    write_models(root, [box_model(), banana])
    write_camera_json(root, K, W, H, DEPTH_SCALE)
    write_split_index(root, "test", min_visib_fract=0.1)
    obs, _ = open_bop(root, "test")
    rows = [
        ResultRow(t.scene_id, t.im_id, t.obj_id, 1.0, np.eye(3), np.array([0.0, 0.0, 800.0]))
        for t in obs.targets()
    ]
    write_results_csv(root / "results.csv", rows)
    return root


def adapt_inputs(root: Path) -> None:
    """What ``ossid adapt`` reads of the dataset before and during its loop: its input
    checks (targets, names, weights) and every target's observation through the stream."""
    from ossid.online import Stream
    from ossid.run import RunConfig, check_inputs

    check_inputs(RunConfig(data=str(root), variants=("baseline",)))
    stream = Stream(root)
    for t in stream.targets():
        o = stream.observation(t.scene_id, t.im_id)
        assert np.isfinite(o.K).all() and o.depth_mm.shape == o.rgb.shape[:2]


def score_poses(root: Path) -> None:
    """What ``ossid eval-pose`` does on the dataset (the results CSV inside it)."""
    res = evaluate_poses(root, root / "results.csv", "test")
    assert 0.0 <= res["ar"] <= 100.0


def read_everything(root: Path) -> None:
    """What the reader's users read: every observation, instance, mask, camera pose, the
    models, names and targets."""
    obs, gt = open_bop(root, "test")
    for s in obs.scene_ids():
        for i in obs.image_ids(s):
            o = obs.observation(s, i)
            assert o.rgb.dtype == np.uint8 and o.depth_mm.dtype == np.float32
            assert np.isfinite(o.K).all()
            for inst in gt.instances(s, i):
                assert gt.mask(s, i, inst.gt_index).shape == o.rgb.shape[:2]
                assert gt.mask_visib(s, i, inst.gt_index).shape == o.rgb.shape[:2]
                assert np.isfinite(inst.T_cam_obj_m).all()
            gt.camera_pose(s, i)
    for m in obs.models().values():
        assert np.isfinite(m.vertices_mm).all() and float(m.info["diameter"]) > 0
    model_names(root)
    obs.targets()


def _json_paths(data, prefix=()):
    """Every (path, value) inside a JSON value."""
    yield prefix, data
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _json_paths(v, prefix + (k,))
    elif isinstance(data, list):
        for k, v in enumerate(data):
            yield from _json_paths(v, prefix + (k,))


def _set(data, path, value, drop=False):
    for k in path[:-1]:
        data = data[k]
    if drop:
        del data[path[-1]]
    else:
        data[path[-1]] = value


def mutate(root: Path, rng: np.random.Generator) -> str:
    """Applies one seeded mutation to the dataset at ``root``; returns what it did."""
    # the dataset's files (results.csv is the run's, not the dataset's)
    files = sorted(p for p in root.rglob("*") if p.is_file() and p.name != "results.csv")
    path = files[rng.integers(len(files))]
    rel = path.relative_to(root)
    kinds = ["delete", "truncate", "garbage"]
    if path.suffix == ".json":
        kinds += ["type", "type", "drop", "drop", "number", "number"]
    if path.suffix == ".png":
        kinds += ["size", "dtype", "channels"]
    kinds.append("scene_name")
    kind = kinds[rng.integers(len(kinds))]
    if kind == "delete":
        path.unlink()
    elif kind == "truncate":
        data = path.read_bytes()
        path.write_bytes(data[: int(len(data) * rng.uniform(0, 0.9))])
    elif kind == "garbage":
        path.write_bytes(rng.integers(0, 256, int(rng.integers(1, 64)), dtype=np.uint8).tobytes())
    elif kind in ("type", "drop", "number"):
        data = json.loads(path.read_text())
        nodes = [(p, v) for p, v in _json_paths(data) if p]
        if kind == "number":
            nodes = [
                (p, v) for p, v in nodes if isinstance(v, (int, float)) and not isinstance(v, bool)
            ]
        if not nodes:
            path.write_text("null")
            return f"{rel}: null"
        p, v = nodes[rng.integers(len(nodes))]
        if kind == "drop":
            _set(data, p, None, drop=True)
        elif kind == "type":
            others = ["text", None, [1, 2], {"a": 1}, True, 3.5]
            _set(data, p, others[rng.integers(len(others))])
        else:
            bad = [math.nan, -abs(v) - 1.0, math.inf, 1e308, 0]
            _set(data, p, bad[rng.integers(len(bad))])
        path.write_text(json.dumps(data))  # NaN and Infinity as Python's json writes them
        return f"{rel}: {kind} at {list(p)}"
    elif kind == "size":
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if img is None:
            return f"{rel}: unreadable already"
        cv2.imwrite(str(path), cv2.resize(img, (img.shape[1] + 3, img.shape[0] - 2)))
    elif kind == "dtype":
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if img is None:
            return f"{rel}: unreadable already"
        other = np.uint16 if img.dtype == np.uint8 else np.uint8
        cv2.imwrite(str(path), img.astype(other))
    elif kind == "channels":
        img = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if img is None:
            return f"{rel}: unreadable already"
        img = img[..., 0] if img.ndim == 3 else np.dstack([img] * 3)
        cv2.imwrite(str(path), img)
    elif kind == "scene_name":
        scene = root / "test" / sorted(p.name for p in (root / "test").iterdir())[0]
        scene.rename(scene.with_name(["1", "scene_a", "0000001"][rng.integers(3)]))
        return f"scene folder {scene.name} renamed"
    return f"{rel}: {kind}"


def test_every_mutation_ends_in_success_or_a_dataset_error_naming_a_file(valid, tmp_path):
    read_everything(valid)  # the unmutated dataset is valid
    score_poses(valid)
    adapt_inputs(valid)
    rng = np.random.default_rng(SEED)
    failures, outcomes = [], {"ok": 0, "dataset error": 0}
    for n in range(N_MUTATIONS):
        root = tmp_path / f"m{n:03d}"
        shutil.copytree(valid, root)
        what = mutate(root, rng)
        works = (
            (read_everything, score_poses, adapt_inputs)
            if n % EVAL_EVERY == 0
            else (read_everything,)
        )
        for work in works:
            try:
                work(root)
                outcomes["ok"] += 1
            except (BopFormatError, ResultsFormatError) as e:
                outcomes["dataset error"] += 1
                if str(root) not in str(e):
                    failures.append(f"{what} ({work.__name__}): names no file of it: {e}")
            except Exception as e:  # noqa: BLE001 - what the fuzzer hunts
                failures.append(f"{what} ({work.__name__}): {type(e).__name__}: {e}")
        shutil.rmtree(root)
    assert not failures, f"{len(failures)} of {N_MUTATIONS}:\n" + "\n".join(failures)
    assert outcomes["dataset error"] >= N_MUTATIONS // 3  # many mutations break something
