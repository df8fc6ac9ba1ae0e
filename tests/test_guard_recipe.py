"""The ground-truth guard on the headline path: the shipped ``ossid`` recipe (carried labels
with ICP, the overlap rule, the support and colour bars, the object guard, the top-box
cascade), with the shipped detector and scorer, on a simulated stream long enough that some
poses are rejected and some labels carried, run on the dataset and on a copy that keeps only
what a robot has: images, intrinsics, depth, the models and the targets list (listed
setting), or the inventory (inventory setting: the BOP 2019 list removed too), or nothing
more (library setting, BOP 2024's: the inventory removed too). Every record field but the
measured times, and every label, must be equal."""

from __future__ import annotations

import json
import shutil
from dataclasses import replace

import pytest

#: files of a simulated dataset that hold ground truth or could rebuild it (the scene's own
#: record, with every object's world pose, and the generation config with its seed)
GROUND_TRUTH_FILES = ("scene_sim.json", "ossid_dataset.json", "ossid_config_resolved.json")


def robot_copy(data, dest, keep_targets: bool = True, keep_inventory: bool = True):
    """A copy of ``data`` without any ground truth: scene_gt*.json, mask/, mask_visib/, the
    COCO annotations, the simulation's files and the camera's world pose
    (``cam_R_w2c``/``cam_t_w2c`` of scene_camera.json); without ``keep_targets`` also the
    BOP 2019 target list (made from ground truth), leaving the images list and the inventory;
    without ``keep_inventory`` also the inventory (made from the simulator's own record)."""
    shutil.copytree(data, dest)
    if not keep_targets:
        (dest / "test_targets_bop19.json").unlink()
    if not keep_inventory:
        (dest / "inventory.json").unlink()
    for p in list(dest.rglob("*")):
        if p.is_dir() and p.name in ("mask", "mask_visib"):
            shutil.rmtree(p)
    for p in list(dest.rglob("*")):
        gt = p.name.startswith("scene_gt") or p.name.endswith("_gt_coco.json")
        if p.is_file() and (gt or p.name in GROUND_TRUTH_FILES):
            p.unlink()
    for cam in dest.rglob("scene_camera.json"):
        entries = json.loads(cam.read_text())
        for e in entries.values():
            del e["cam_R_w2c"], e["cam_t_w2c"]
        cam.write_text(json.dumps(entries))
    return dest


@pytest.fixture(scope="module")
def stream(tmp_path_factory):
    from ossid.configs import load_named
    from sim.config import GenerateConfig
    from sim.generate import generate

    tmp = tmp_path_factory.mktemp("guard")
    cfg = load_named(GenerateConfig, "ycbv_novel", "scenes", ["scenes=1", "frames=8", "seed=5900"])
    generate(cfg, tmp / "data")
    return tmp / "data"


@pytest.mark.parametrize("setting", ["listed", "inventory", "library"])
def test_the_shipped_recipe_gives_the_same_outputs_without_any_ground_truth(
    stream, tmp_path, setting
):
    from ossid.run import RunConfig, adapt_variant
    from sim.bop import BopGroundTruth

    blind = robot_copy(
        stream,
        tmp_path / "blind",
        keep_targets=setting == "listed",
        keep_inventory=setting != "library",
    )
    left = {p.name for p in blind.rglob("*") if p.is_file()}
    assert not any(n.startswith("scene_gt") or n in GROUND_TRUTH_FILES for n in left)
    assert "cam_R_w2c" not in (next(blind.rglob("scene_camera.json"))).read_text()
    assert ("test_targets_bop19.json" in left) == (setting == "listed")
    assert ("inventory.json" in left) == (setting != "library")

    def run(root, out):
        exp = RunConfig(targets=setting)  # the ossid recipe, shipped weights
        adapt = replace(exp.adapt, rounds=replace(exp.adapt.rounds, every=8))  # rounds happen
        exp = replace(exp, data=str(root), variants=("ossid",), pose_cache=False, adapt=adapt)
        state = adapt_variant(exp, "ossid", out).state
        times = ("t_detector", "t_pose", "t_finetune")
        records = [{k: v for k, v in r.to_dict().items() if k not in times} for r in state.records]
        return records, [lb.to_dict() for lb in state.labels], state

    records, labels, state = run(stream, tmp_path / "a")
    # the path is exercised: poses rejected, labels made and carried, rounds trained, and the
    # object guard handing some objects to the finetuned weights
    rejected = [r for r in state.records if r.pose.verdicts and not all(r.pose.verdicts.values())]
    assert rejected and labels and state.rounds >= 1
    assert sum(r.carried for r in state.records) >= 1
    assert any(not r.detection.pretrained for r in state.records[len(state.records) // 2 :])
    if setting != "listed":  # some queries are of objects the frame does not show
        gt = BopGroundTruth(stream, "test")

        def shown(r):
            return any(
                g.obj_id == r.obj_id and (g.visib_fract or 0.0) >= 0.1
                for g in gt.instances(r.scene_id, r.im_id)
            )

        assert any(not shown(r) for r in state.records)
    assert run(blind, tmp_path / "b")[:2] == (records, labels)
