"""Dataset identity and resume: what a folder must hold to be resumed or extended, the
dataset-level files, and the publish rule for a finished scene folder."""

from __future__ import annotations

import json
import logging
import os
import shutil
from pathlib import Path

from sim.assets import ASSET_VERSION, load_object
from sim.bop import ModelRecord, write_camera_json, write_json, write_models
from sim.cameras import intrinsics_from_config
from sim.config import GenerateConfig, identity_dict
from sim.configlib import to_dict
from sim.generate.sampling import object_table

log = logging.getLogger(__name__)

DATASET_FILE = "ossid_dataset.json"


# 2: mask_visib is clipped to mask (the BOP invariant; 1 let an edge pixel through)
FORMAT_VERSION = 2


class DatasetMismatchError(ValueError):
    """The output folder already holds a different dataset."""


def scene_dir(root: Path, cfg: GenerateConfig, scene_id: int) -> Path:
    return Path(root) / cfg.output.split / f"{scene_id:06d}"


def publish_scene(tmp: Path, final: Path) -> None:
    """Renames a complete scene folder ``tmp`` to ``final``. If another process made the same
    scene meanwhile (same config and seed, so the same bytes), its copy is kept."""
    try:
        os.replace(tmp, final)
    except OSError:
        if not final.is_dir():
            raise
        log.info("%s was completed by another process", final)


def _dataset_identity(cfg: GenerateConfig) -> dict:
    """What must match for a folder to be resumed or extended: the config (but the scene
    count), the resolved objects, and the versions of the format and of asset processing."""
    d = identity_dict(cfg)  # (settings added later, at their "as before" value, left out)
    d.pop("scenes")  # a dataset may be extended with more scenes
    d["render"].pop("threads")  # Blender's CPU threads: the same bytes (bench/photoreal.py)
    targets, distractors = object_table(cfg)
    d["resolved_objects"] = {"targets": targets, "distractors": distractors}
    d["versions"] = {"format": FORMAT_VERSION, "assets": ASSET_VERSION}
    return d


def pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_tmp(folder: Path) -> None:
    """Removes partial scenes of killed runs (``.tmp_<scene>_<pid>`` whose process is gone),
    leaving those of a run that is still writing into the same folder."""
    for leftover in folder.glob(".tmp_*"):
        pid = leftover.name.rsplit("_", 1)[-1]
        if pid.isdigit() and int(pid) != os.getpid() and pid_alive(int(pid)):
            continue
        shutil.rmtree(leftover, ignore_errors=True)


def prepare_root(cfg: GenerateConfig, root: Path) -> None:
    """Checks or writes the dataset-level files: identity, camera.json, models/."""
    root = Path(root)
    ident_file = root / DATASET_FILE
    if ident_file.exists():
        try:
            existing = json.loads(ident_file.read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise DatasetMismatchError(
                f"{ident_file}: unreadable ({err}); not overwriting"
            ) from None
        if existing.get("config_identity") != _dataset_identity(cfg):
            old, new = existing.get("config_identity", {}), _dataset_identity(cfg)
            diff = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
            raise DatasetMismatchError(
                f"{root} holds a different dataset (differs in: {', '.join(diff)}); "
                "choose another --out or delete it"
            )
    elif root.exists() and any(not p.name.startswith(".") for p in root.iterdir()):
        # (hidden entries are our own temporary files from a run killed before this point)
        raise DatasetMismatchError(
            f"{root} is not empty and holds no {DATASET_FILE}: not an "
            "ossid-sim dataset; choose another --out"
        )
    targets, distractors = object_table(cfg)
    # Load (and so validate) every object before anything is written: a missing or unreadable
    # mesh must fail here, leaving no half-made dataset behind.
    assets = [
        load_object(name, cfg.objects.face_budget, cfg.physics.density_kg_m3) for name in targets
    ]
    for name in distractors:
        load_object(name, cfg.objects.face_budget, cfg.physics.density_kg_m3)
    root.mkdir(parents=True, exist_ok=True)
    if not ident_file.exists():  # first, so a killed run is still recognised as this dataset
        payload = {
            "format_version": FORMAT_VERSION,
            "seed": cfg.seed,
            "config": to_dict(cfg),
            "config_identity": _dataset_identity(cfg),
            "objects": {str(i + 1): n for i, n in enumerate(targets)},
        }
        write_json(ident_file, payload)
    if not (root / "models" / "models_info.json").exists():
        tmp = root / f".tmp_models_{os.getpid()}"
        remove_stale_tmp(root)
        records = [
            ModelRecord(
                obj_id=i + 1,
                name=a.name,
                vertices_m=a.vertices,
                faces=a.faces,
                vertex_colors=a.vertex_colors(),
                symmetries_continuous=a.symmetries_continuous,
                symmetries_discrete=a.symmetries_discrete,
            )
            for i, a in enumerate(assets)
        ]
        write_models(tmp, records)
        shutil.rmtree(root / "models", ignore_errors=True)
        os.replace(tmp / "models", root / "models")
        shutil.rmtree(tmp, ignore_errors=True)
    intr = intrinsics_from_config(cfg.camera)
    write_camera_json(root, intr.K, intr.width, intr.height, cfg.output.depth_scale)
    split_dir = root / cfg.output.split
    split_dir.mkdir(exist_ok=True)
    remove_stale_tmp(split_dir)
