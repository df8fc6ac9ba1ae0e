"""Named object splits (``sim/data/splits.yaml``) and user object folders.

A split spec is one of:

* a name in ``sim/data/splits.yaml`` (``ycbv``: the 21 YCB-Video objects, our novel objects;
  ``pretrain``: everything else, disjoint from ``ycbv``);
* ``bop:<models dir>``: every ``obj_XXXXXX.ply`` of a BOP ``models/`` folder (mm);
* ``meshes:<folder>``: every mesh file (.obj .ply .stl .off .glb) in a folder (metres);
* any of these followed by a Python slice, ``NAME[start:stop:step]``: that selection of its
  fixed order (``pretrain[0::2]`` and ``pretrain[1::2]`` are disjoint halves, e.g. targets
  and distractors of a calibration stream).
"""

from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import yaml

from sim.assets import AssetError

SPLITS_FILE = Path(__file__).resolve().parent / "data" / "splits.yaml"  # package data
MESH_SUFFIXES = {".obj", ".ply", ".stl", ".off", ".glb", ".gltf"}


@lru_cache(maxsize=4)
def named_splits(path: str = str(SPLITS_FILE)) -> dict[str, tuple[str, ...]]:
    data = yaml.safe_load(Path(path).read_text())
    return {k: tuple(v) for k, v in data.items()}


SLICE = re.compile(r"^(?P<base>.+)\[(?P<a>-?\d*):(?P<b>-?\d*)(?::(?P<c>-?\d*))?\]$")


def resolve_split(spec: str) -> list[str]:
    """Object names (see :mod:`sim.assets`) of split ``spec``, in a fixed order."""
    m = SLICE.match(spec)
    if m:
        a, b, c = (int(v) if v else None for v in (m["a"], m["b"], m["c"]))
        if c == 0:
            raise AssetError(f"split '{spec}': slice step cannot be zero")
        names = resolve_split(m["base"])[slice(a, b, c)]
        if not names:
            raise AssetError(f"split '{spec}' selects no objects")
        return names
    if spec.startswith("bop:"):
        models = Path(spec[4:]).expanduser()
        if not models.is_dir():
            raise AssetError(f"BOP models folder not found: {models}")
        ids = sorted(
            int(m.group(1))
            for p in models.iterdir()
            if (m := re.fullmatch(r"obj_(\d{6})\.ply", p.name))
        )
        if not ids:
            raise AssetError(f"no obj_XXXXXX.ply files in BOP models folder {models}")
        return [f"bop/{models.resolve()}/{i}" for i in ids]
    if spec.startswith("meshes:"):
        folder = Path(spec[7:]).expanduser()
        if not folder.is_dir():
            raise AssetError(f"mesh folder not found: {folder}")
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
        if not files:
            raise AssetError(f"no mesh files ({', '.join(sorted(MESH_SUFFIXES))}) in {folder}")
        return [f"mesh/{p.resolve()}" for p in files]
    splits = named_splits()
    if spec not in splits:
        raise AssetError(
            f"unknown split '{spec}'; named splits: {', '.join(splits)} "
            "(or bop:<models dir>, meshes:<folder>)"
        )
    return list(splits[spec])
