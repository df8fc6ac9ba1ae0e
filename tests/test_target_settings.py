"""The target settings (``targets: listed | inventory | library``), the files they read
(``test_targets_bop24.json``, ``inventory.json``) and ``ossid index`` writing them for a
recording without ground truth."""

from __future__ import annotations

import json
import shutil

import pytest

from ossid.online import Stream, setting_targets
from sim.bop import (
    BopFormatError,
    BopMissingFileError,
    BopObservations,
    simulated_inventory,
    write_inventory,
    write_models,
    write_split_index,
)
from tests.test_bop import DEPTH_SCALE, H, K, W, box_model, make_frame, write_scene


@pytest.fixture
def dataset(tmp_path):
    """Scene 1 (images 0 and 3) and scene 2 (image 1); objects 5 and 10 in every image, a
    model for object 5 only."""
    from sim.bop import write_camera_json

    root = tmp_path / "data"
    for scene_id, fs in {1: [make_frame(0), make_frame(3)], 2: [make_frame(1, seed=7)]}.items():
        write_scene(root / "test" / f"{scene_id:06d}", fs)
    write_models(root, [box_model()])
    write_camera_json(root, K, W, H, DEPTH_SCALE)
    write_split_index(root, "test")
    return root


def keys(targets):
    return [(t.scene_id, t.im_id, t.obj_id, t.inst_count) for t in targets]


def test_the_index_lists_images_only_for_bop24(dataset):
    images = json.loads((dataset / "test_targets_bop24.json").read_text())
    assert images == [
        {"im_id": 0, "scene_id": 1},
        {"im_id": 3, "scene_id": 1},
        {"im_id": 1, "scene_id": 2},
    ]
    assert BopObservations(dataset, "test").test_images() == [(1, 0), (1, 3), (2, 1)]


def test_inventory_and_library_settings_query_every_object_without_the_target_list(dataset):
    write_inventory(dataset, {1: [10, 7, 5, 7], 2: [5]})
    (dataset / "test_targets_bop19.json").unlink()  # made from ground truth: never read
    obs = BopObservations(dataset, "test")
    assert keys(setting_targets(obs, "inventory")) == [
        (1, 0, 5, 1),
        (1, 0, 7, 1),  # in the inventory, absent from every image: queried all the same
        (1, 0, 10, 1),
        (1, 3, 5, 1),
        (1, 3, 7, 1),
        (1, 3, 10, 1),
        (2, 1, 5, 1),
    ]
    assert keys(setting_targets(obs, "library")) == [(1, 0, 5, 1), (1, 3, 5, 1), (2, 1, 5, 1)]
    with pytest.raises(BopMissingFileError, match="test_targets_bop19"):
        setting_targets(obs, "listed")
    s = Stream(dataset, targets="inventory", max_frames=2)
    assert s.frames() == [(1, 0), (1, 3)] and len(s.targets()) == 6
    import pickle

    assert keys(pickle.loads(pickle.dumps(s)).targets()) == keys(s.targets())


def test_the_listed_setting_reads_the_bop19_targets(dataset):
    obs = BopObservations(dataset, "test")
    assert keys(setting_targets(obs, "listed")) == keys(obs.targets())
    with pytest.raises(ValueError, match="not in listed, inventory, library"):
        setting_targets(obs, "visible")


def test_a_missing_or_partial_inventory_is_named(dataset):
    obs = BopObservations(dataset, "test")
    with pytest.raises(BopMissingFileError, match="ossid index DATA --inventory"):
        obs.inventory()
    write_inventory(dataset, {1: [5]})
    with pytest.raises(BopFormatError, match=r"no inventory for scene\(s\) \[2\]"):
        BopObservations(dataset, "test").inventory()


def test_the_simulator_inventory_leaves_distractors_out(dataset):
    scene = dataset / "test" / "000001"
    objects = [
        {"obj_id": 10, "is_distractor": False},
        {"obj_id": 5, "is_distractor": False},
        {"obj_id": 99, "is_distractor": True},
    ]
    (scene / "scene_sim.json").write_text(json.dumps({"objects": objects}))
    assert simulated_inventory(dataset, "test") == {1: [5, 10]}  # scene 2 has no record


def test_the_setting_is_a_checked_top_level_key():
    from ossid.run import RunConfig
    from sim.configlib import ConfigError

    assert RunConfig().targets == "listed"
    assert RunConfig(targets="inventory").targets == "inventory"
    with pytest.raises(ConfigError, match="targets"):
        RunConfig(targets="visible")
    # the earlier name of the inventory setting is refused, naming the new one
    with pytest.raises(ConfigError, match="now called 'inventory'"):
        RunConfig(targets="scene")
    with pytest.raises(ValueError, match="now called 'inventory'"):
        Stream("nowhere", targets="scene")


def test_index_writes_the_bop24_targets_and_inventory_of_a_recording_without_ground_truth(
    dataset, tmp_path, capsys
):
    from ossid.cli.main import main

    rec = tmp_path / "recording"
    shutil.copytree(dataset, rec)
    for p in list(rec.rglob("*")):
        if p.is_dir() and p.name in ("mask", "mask_visib"):
            shutil.rmtree(p)
    for p in list(rec.rglob("*")):
        if p.is_file() and (p.name.startswith(("scene_gt", "test_targets")) or "coco" in p.name):
            p.unlink()
    assert main(["index", str(rec), "--inventory", "10,5"]) == 0
    out = capsys.readouterr().out
    assert "no ground truth" in out and not (rec / "test_targets_bop19.json").exists()
    assert json.loads((rec / "inventory.json").read_text()) == {"1": [5, 10], "2": [5, 10]}
    s = Stream(rec, targets="inventory")
    assert keys(s.targets()) == [
        (1, 0, 5, 1),
        (1, 0, 10, 1),
        (1, 3, 5, 1),
        (1, 3, 10, 1),
        (2, 1, 5, 1),
        (2, 1, 10, 1),
    ]
    assert main(["index", str(rec), "--inventory", "x"]) == 2
