"""The object models of a BOP dataset's ``models/`` and the names methods load them by."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.bop.files import BopFormatError, BopMissingFileError, int_keyed, load_json, positive_number

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ObjectModel:
    """An object model from ``models/``: ``vertices_mm`` (N, 3) float64, ``faces`` (F, 3),
    ``vertex_colors`` (N, 3) uint8 or None (e.g. textured models), ``info``: its
    ``models_info.json`` entry (diameter, extents, symmetries in mm)."""

    obj_id: int
    name: str
    vertices_mm: np.ndarray
    faces: np.ndarray
    vertex_colors: np.ndarray | None
    info: dict


#: asset sources resolved inside the installed asset libraries (sim.assets), not the disk
LIBRARY_SOURCES = ("ycb", "proc", "pbd")


def library_name(name: str) -> bool:
    """Whether ``name`` is an object of the installed asset libraries (``ycb/``, ``proc/``,
    ``pbd/`` and a relative key without ``..``): loading it reads no user-named file."""
    source, _, key = name.partition("/")
    parts = Path(key).parts
    return (
        source in LIBRARY_SOURCES
        and bool(key)
        and "\\" not in key
        and not Path(key).is_absolute()
        and ".." not in parts
    )


def model_names(root: str | Path, required: bool = True) -> dict[int, str]:
    """obj_id -> the object name (an asset URI, :mod:`sim.assets`) a method loads meshes and
    templates by, for every model of ``root/models``.

    A name of ``models/models_names.json`` (written by ``ossid generate``) is kept when it
    names an asset library object (:func:`library_name`). Any other object (a user mesh or
    BOP model named by its path, an unsafe name, a dataset another tool wrote with no such
    file) is loaded from the dataset's own ``models/obj_XXXXXX.ply``
    (``bop/<root>/models/<obj_id>``): a dataset cannot make the loader read a file outside
    its ``models/``. No model at all: :class:`BopMissingFileError`, or ``{}`` when not
    ``required``."""
    models_dir = Path(root) / "models"
    listed = listed_names(models_dir)
    ids = set(listed)
    if models_dir.is_dir():
        for ply in models_dir.glob("obj_*.ply"):
            digits = ply.stem[4:]
            if digits.isdigit():
                ids.add(int(digits))
    if not ids:
        if not required:
            return {}
        raise BopMissingFileError(
            models_dir, "no object models (models/obj_XXXXXX.ply or models_names.json)"
        )
    own = models_dir.resolve()
    return {
        i: listed[i] if library_name(listed.get(i, "")) else f"bop/{own}/{i}" for i in sorted(ids)
    }


def listed_names(models_dir: Path) -> dict[int, str]:
    """``models_names.json`` as written (obj_id -> name), or ``{}`` without it."""
    path = models_dir / "models_names.json"
    if not path.is_file():
        return {}
    return {k: str(v) for k, v in int_keyed(path, load_json(path)).items()}


def load_models(models_dir: Path) -> dict[int, ObjectModel]:
    import trimesh

    info_path = models_dir / "models_info.json"
    infos = int_keyed(info_path, load_json(info_path))
    names = listed_names(models_dir)  # as written: a label, never a path to load
    out = {}
    for obj_id in sorted(infos):
        if not isinstance(infos[obj_id], dict) or "diameter" not in infos[obj_id]:
            raise BopFormatError(info_path, f"obj {obj_id}: expected an object with a diameter")
        positive_number(info_path, f"obj {obj_id}: diameter", infos[obj_id]["diameter"])
        path = models_dir / f"obj_{obj_id:06d}.ply"
        if not path.is_file():
            raise BopMissingFileError(path, "model listed in models_info.json does not exist")
        try:
            geom = trimesh.load(path, process=False, force=None)
        except Exception as e:  # trimesh raises many types on bad files
            raise BopFormatError(path, f"cannot be read as a mesh ({e})") from e
        vertices = np.asarray(getattr(geom, "vertices", np.zeros((0, 3))), dtype=np.float64)
        if not len(vertices) or not np.isfinite(vertices).all():
            raise BopFormatError(path, "no vertices, or vertices that are not finite")
        faces = np.asarray(getattr(geom, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
        colors = None
        visual = getattr(geom, "visual", None)
        if visual is not None and getattr(visual, "kind", None) == "vertex":
            colors = np.asarray(visual.vertex_colors)[:, :3].astype(np.uint8)
        elif isinstance(geom, trimesh.PointCloud) and geom.colors is not None and len(geom.colors):
            colors = np.asarray(geom.colors)[:, :3].astype(np.uint8)
        out[obj_id] = ObjectModel(
            obj_id=obj_id,
            name=names.get(obj_id, str(obj_id)),
            vertices_mm=vertices,
            faces=faces,
            vertex_colors=colors,
            info=dict(infos[obj_id]),
        )
    logger.debug("loaded %d models from %s", len(out), models_dir)
    return out
