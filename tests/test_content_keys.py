"""Resume keys follow contents, not paths: a dataset or weights file rewritten in place gets a
new key, an unchanged copy elsewhere keeps it."""

from __future__ import annotations

import shutil

from ossid.common import dataset_digest, file_digest
from ossid.run import RunConfig, variant_key
from tests.helpers import paper_adapt


def _foreign_dataset(root):
    """A BOP layout another tool wrote (no ossid_dataset.json)."""
    (root / "models").mkdir(parents=True)
    (root / "models" / "obj_000001.ply").write_bytes(b"ply\nformat ascii 1.0\n")
    (root / "test" / "000000").mkdir(parents=True)
    (root / "test" / "000000" / "scene_camera.json").write_text('{"0": {}}')
    (root / "train_pbr").mkdir()
    (root / "train_pbr" / "huge.bin").write_bytes(b"x")
    return root


def test_a_foreign_dataset_is_keyed_by_its_files_of_the_split_read(tmp_path):
    a = _foreign_dataset(tmp_path / "a")
    key = dataset_digest(a, "test")
    assert dataset_digest(shutil.copytree(a, tmp_path / "b"), "test") == key  # path-free
    (a / "train_pbr" / "huge.bin").write_bytes(b"y")  # another split: not read
    assert dataset_digest(a, "test") == key
    (a / "test" / "000000" / "scene_camera.json").write_text('{"0": {"cam_K": []}}')
    assert dataset_digest(a, "test") != key
    assert dataset_digest(a, "test") != dataset_digest(a, "train_pbr")


def test_an_ossid_dataset_is_keyed_by_its_identity_and_its_scenes(tmp_path):
    root = tmp_path / "d"
    (root / "test" / "000000").mkdir(parents=True)
    (root / "ossid_dataset.json").write_text('{"seed": 1}')
    key = dataset_digest(root, "test")
    (root / "test" / "000001").mkdir()  # extended with a scene
    extended = dataset_digest(root, "test")
    assert extended != key
    (root / "ossid_dataset.json").write_text('{"seed": 2}')
    assert dataset_digest(root, "test") not in (key, extended)


def test_file_digest_is_sha256_of_the_bytes(tmp_path):
    import hashlib

    p = tmp_path / "w.pt"
    p.write_bytes(b"weights" * 300_000)  # more than one read chunk
    assert file_digest(p) == hashlib.sha256(b"weights" * 300_000).hexdigest()


def test_a_detector_retrained_at_the_same_path_changes_every_variant_key(tmp_path):
    root = tmp_path / "d"
    (root / "test").mkdir(parents=True)
    (root / "ossid_dataset.json").write_text("{}")
    det = tmp_path / "detector.pt"
    shutil.copy("weights/detector_pretrain.pt", det)
    exp = RunConfig(data=str(root), detector=str(det), scorer="weights/scorer_pretrain.pt")
    before = {v: variant_key(exp, v, {}) for v in ("baseline", "ossid")}
    with open(det, "ab") as f:  # "retrained": other bytes at the same path
        f.write(b"\0")
    after = {v: variant_key(exp, v, {}) for v in ("baseline", "ossid")}
    assert all(before[v] != after[v] for v in before)


def test_a_copied_dataset_and_weights_keep_every_variant_key(tmp_path):
    root = tmp_path / "a" / "d"
    (root / "test" / "000000").mkdir(parents=True)
    (root / "ossid_dataset.json").write_text('{"seed": 1}')
    det = tmp_path / "a" / "detector.pt"
    shutil.copy("weights/detector_pretrain.pt", det)
    exp = RunConfig(data=str(root), detector=str(det), scorer="weights/scorer_pretrain.pt")
    shutil.copytree(tmp_path / "a", tmp_path / "b")  # the experiment folder copied
    moved = RunConfig(
        data=str(tmp_path / "b" / "d"),
        detector=str(tmp_path / "b" / "detector.pt"),
        scorer="weights/scorer_pretrain.pt",
    )
    for v in ("baseline", "zephyr", "ossid", "oracle"):
        assert variant_key(moved, v, {}) == variant_key(exp, v, {})
    (tmp_path / "b" / "d" / "test" / "000001").mkdir()  # then the copy changes: a new key
    assert variant_key(moved, "baseline", {}) != variant_key(exp, "baseline", {})


def test_the_identity_file_name_is_the_generators():
    from ossid.common.hashing import DATASET_FILE as keyed
    from sim.generate.identity import DATASET_FILE

    assert keyed == DATASET_FILE


def test_a_variant_is_keyed_by_the_settings_it_reads_only(tmp_path):
    from dataclasses import replace

    root = tmp_path / "d"
    (root / "test").mkdir(parents=True)
    (root / "ossid_dataset.json").write_text("{}")
    # the paper recipe's settings (the plain loop), so each check turns one setting on
    exp = RunConfig(
        data=str(root),
        scorer="weights/scorer_pretrain.pt",
        full_frame_sampling="equal",
        adapt=paper_adapt(),
    )
    variants = ("baseline", "zephyr", "ossid", "oracle", "transductive")

    def keys(**adapt):
        e = replace(exp, adapt=paper_adapt(**adapt))
        return {v: variant_key(e, v, {}) for v in variants}

    base = keys()

    def changed(**adapt):
        k = keys(**adapt)
        return {v for v in variants if k[v] != base[v]}

    assert changed(accept={"threshold": 0.9}) == {"ossid", "transductive"}  # the oracle: none
    assert changed(oracle={"label_noise": 0.2}) == {"oracle"}
    assert changed(rounds={"lr": 3e-3}) == {"ossid", "oracle", "transductive"}
    assert changed(rounds={"every": 4}) == {"ossid", "oracle"}  # transductive has no rounds
    assert changed(n_templates=20) == {"baseline", "ossid", "oracle", "transductive"}
    assert changed(accept={"min_px": 50}) == set(variants) - {"baseline"}
    assert changed(transductive={"epochs": 5}) == {"transductive"}
    assert changed(seed=1) == {"ossid", "oracle", "transductive"}
    assert changed(crop={"score": 0.2}) == {"baseline", "ossid", "oracle", "transductive"}
    # the object guard: read by the variants that finetune online
    assert changed(policy={"min_object_labels": 3}) == {"ossid", "oracle"}
    # the support-plane filter: read by the variants that accept poses
    assert changed(accept={"support": 0.2}) == {"ossid", "transductive"}
    # its margin is read only with the filter on
    assert changed(accept={"support_margin_m": 0.02}) == set()
    both = {"support": 0.2, "support_margin_m": 0.02}
    assert changed(accept=both) == {"ossid", "transductive"}
    assert keys(accept=both)["ossid"] != keys(accept={"support": 0.2})["ossid"]
    # carried labels: off, their settings are not read; on, by the variants that accept
    assert changed(carry={"tol_m": 0.05}) == set()
    assert changed(carry={"frames": 3}) == {"ossid", "transductive"}
    # an oracle that searches no pose never reads the pose region's settings
    no_pose = keys(oracle={"pose": False})
    crop = keys(oracle={"pose": False}, crop={"score": 0.2, "enlarge": 1.6})
    assert crop["oracle"] == no_pose["oracle"]
    assert {v for v in variants if crop[v] != no_pose[v]} == {"baseline", "ossid", "transductive"}
    # run-level settings reach every variant
    other = replace(exp, full_frame_sampling="coarse")
    assert all(variant_key(other, v, {}) != base[v] for v in variants)
