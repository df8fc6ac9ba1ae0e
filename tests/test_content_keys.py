"""Resume keys follow contents, not paths: a dataset or weights file rewritten in place gets a
new key, an unchanged copy elsewhere keeps it."""

from __future__ import annotations

import shutil

from ossid.common import dataset_digest, file_digest
from ossid.experiment import ExperimentConfig, variant_key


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
    exp = ExperimentConfig(data=str(root), detector=str(det), scorer="weights/scorer_pretrain.pt")
    before = {v: variant_key(exp, v, {}) for v in ("baseline", "ossid")}
    with open(det, "ab") as f:  # "retrained": other bytes at the same path
        f.write(b"\0")
    after = {v: variant_key(exp, v, {}) for v in ("baseline", "ossid")}
    assert all(before[v] != after[v] for v in before)


def test_the_identity_file_name_is_the_generators():
    from ossid.common.hashing import DATASET_FILE as keyed
    from sim.generate.identity import DATASET_FILE

    assert keyed == DATASET_FILE
