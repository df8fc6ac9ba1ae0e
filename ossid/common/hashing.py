"""Short content hashes: settings keys and weight digests that a resume can trust."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

# sim.generate.identity.DATASET_FILE (not imported: that module loads the asset stack)
DATASET_FILE = "ossid_dataset.json"


def settings_key(*parts) -> str:
    """A short hash of JSON-able settings (estimator config, scorer file hash, data path)."""
    return hashlib.sha1(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:16]


def model_digest(model) -> str:
    """A hash of a module's weights (not of its file: calibration rewrites the file's meta)."""
    h = hashlib.sha256()
    for name, tensor in sorted(model.state_dict().items()):
        h.update(name.encode())
        h.update(tensor.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()


def file_digest(path) -> str:
    """sha256 of a file's bytes (weights: a file retrained at the same path gets a new key)."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def dataset_digest(root, split: str) -> str:
    """A content key of the part of a BOP dataset a run reads (``split``, ``models/`` and the
    top-level files).

    A dataset this project wrote is identified by its ``ossid_dataset.json`` (config, seed,
    objects, versions: the same file gives the same bytes) plus the scene folders present
    (a dataset may be extended). Any other dataset (BlenderProc's, a BOP download) is hashed
    file by file: relative path and bytes."""
    root = Path(root)
    h = hashlib.sha256(split.encode())
    ident = root / DATASET_FILE
    if ident.is_file():
        h.update(b"ossid:" + ident.read_bytes())
        split_dir = root / split
        scenes = sorted(p.name for p in split_dir.iterdir()) if split_dir.is_dir() else []
        h.update(json.dumps(scenes).encode())
        return h.hexdigest()
    files = [p for p in root.iterdir() if p.is_file()]
    for sub in ("models", split):
        if (root / sub).is_dir():
            files += [p for p in (root / sub).rglob("*") if p.is_file()]
    for p in sorted(files):
        h.update(str(p.relative_to(root)).encode() + b"\0")
        h.update(file_digest(p).encode())
    return h.hexdigest()
