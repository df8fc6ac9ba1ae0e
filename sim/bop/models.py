"""The object models of a BOP dataset we write: ``models/obj_NNNNNN.ply`` (mm, vertex colours
and normals), ``models_info.json`` (diameter, extents, symmetries), ``models_names.json``."""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim.atomic import atomic_write_bytes
from sim.bop.writer import write_json
from sim.transforms import MM_PER_M

logger = logging.getLogger(__name__)


@dataclass
class ModelRecord:
    """One object model for ``models/``: geometry in metres in the object frame.

    ``symmetries_discrete``: 4x4 transforms (translation in metres);
    ``symmetries_continuous``: ``{"axis": [x, y, z], "offset_m": [x, y, z]}``.
    """

    obj_id: int
    name: str
    vertices_m: np.ndarray
    faces: np.ndarray
    vertex_colors: np.ndarray
    symmetries_discrete: list[np.ndarray] = field(default_factory=list)
    symmetries_continuous: list[dict] = field(default_factory=list)


def _max_pairwise_distance(points: np.ndarray, chunk: int = 1024) -> float:
    """Exact max distance between any two of ``points`` (N, 3), in bounded memory."""
    n = len(points)
    if n < 2:
        return 0.0
    best = 0.0
    for i in range(0, n, chunk):
        block = points[i : i + chunk]
        d2 = ((block[:, None, :] - points[None, i:, :]) ** 2).sum(-1)
        best = max(best, float(d2.max()))
    return float(np.sqrt(best))


def model_diameter(vertices: np.ndarray) -> float:
    """Max distance between any two vertices (same unit as ``vertices``), exact: the farthest
    pair lies on the convex hull, so only hull vertices are compared."""
    from scipy.spatial import ConvexHull, QhullError

    pts = np.unique(np.asarray(vertices, dtype=np.float64), axis=0)
    if len(pts) >= 4:
        try:
            pts = pts[ConvexHull(pts).vertices]
        except QhullError:  # flat or degenerate model: compare all vertices
            logger.debug("degenerate convex hull (%d vertices): exhaustive diameter", len(pts))
    return _max_pairwise_distance(pts)


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    if len(faces) == 0:
        return np.zeros_like(vertices)
    import trimesh

    mesh = trimesh.Trimesh(vertices=vertices, faces=faces, process=False)
    return np.asarray(mesh.vertex_normals, dtype=np.float64)


def write_ply(path: Path, vertices: np.ndarray, faces: np.ndarray, colors: np.ndarray) -> None:
    """Binary little-endian PLY: ``x y z nx ny nz red green blue`` (float32, uchar) + faces."""
    vertices = np.asarray(vertices, dtype=np.float64).reshape(-1, 3)
    faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    colors = np.asarray(colors).reshape(-1, 3)
    if len(colors) != len(vertices):
        raise ValueError(f"{path}: {len(colors)} vertex colours for {len(vertices)} vertices")
    if len(faces) and (faces.min() < 0 or faces.max() >= len(vertices)):
        raise ValueError(f"{path}: face index out of range [0, {len(vertices)})")
    normals = _vertex_normals(vertices, faces)
    vdt = np.dtype(
        [(c, "<f4") for c in ("x", "y", "z", "nx", "ny", "nz")]
        + [(c, "u1") for c in ("red", "green", "blue")]
    )
    v = np.empty(len(vertices), dtype=vdt)
    for i, c in enumerate("xyz"):
        v[c] = vertices[:, i]
        v["n" + c] = normals[:, i]
    for i, c in enumerate(("red", "green", "blue")):
        v[c] = colors[:, i]
    fdt = np.dtype([("n", "u1"), ("idx", "<i4", (3,))])
    f = np.empty(len(faces), dtype=fdt)
    f["n"] = 3
    f["idx"] = faces
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        f"element vertex {len(vertices)}\n"
        + "".join(f"property float {c}\n" for c in ("x", "y", "z", "nx", "ny", "nz"))
        + "".join(f"property uchar {c}\n" for c in ("red", "green", "blue"))
        + f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    atomic_write_bytes(Path(path), header.encode("ascii") + v.tobytes() + f.tobytes())


def _model_info(model: ModelRecord) -> dict:
    v_mm = np.asarray(model.vertices_m, dtype=np.float64).reshape(-1, 3) * MM_PER_M
    if len(v_mm) == 0:
        raise ValueError(f"model {model.obj_id} ({model.name}) has no vertices")
    lo, hi = v_mm.min(axis=0), v_mm.max(axis=0)
    size = hi - lo
    info = {"diameter": model_diameter(v_mm)}
    for i, c in enumerate("xyz"):
        info[f"min_{c}"] = float(lo[i])
    for i, c in enumerate("xyz"):
        info[f"size_{c}"] = float(size[i])
    if model.symmetries_discrete:
        syms = []
        for S in model.symmetries_discrete:
            S = np.array(S, dtype=np.float64).reshape(4, 4)
            S[:3, 3] *= MM_PER_M
            syms.append([float(x) for x in S.reshape(-1)])
        info["symmetries_discrete"] = syms
    if model.symmetries_continuous:
        info["symmetries_continuous"] = [
            {
                "axis": [float(x) for x in np.asarray(s["axis"], dtype=np.float64).reshape(3)],
                "offset": [
                    float(x)
                    for x in np.asarray(
                        s.get("offset_m", (0.0, 0.0, 0.0)), dtype=np.float64
                    ).reshape(3)
                    * MM_PER_M
                ],
            }
            for s in model.symmetries_continuous
        ]
    return info


def write_models(root: Path, models: list[ModelRecord]) -> None:
    """Writes ``models/obj_XXXXXX.ply`` (mm), ``models_info.json`` and ``models_names.json``."""
    models_dir = Path(root) / "models"
    models_dir.mkdir(parents=True, exist_ok=True)
    ids = [int(m.obj_id) for m in models]
    if len(set(ids)) != len(ids):
        raise ValueError(f"duplicate obj_id in models: {sorted(ids)}")
    infos, names = {}, {}
    for m in models:
        obj_id = int(m.obj_id)
        if obj_id < 1:
            raise ValueError(f"obj_id must be >= 1 (BOP ids are 1-based), got {obj_id}")
        v_mm = np.asarray(m.vertices_m, dtype=np.float64).reshape(-1, 3) * MM_PER_M
        write_ply(models_dir / f"obj_{obj_id:06d}.ply", v_mm, m.faces, m.vertex_colors)
        infos[obj_id] = _model_info(m)
        names[obj_id] = m.name
    write_json(models_dir / "models_info.json", infos)
    write_json(models_dir / "models_names.json", names)
    logger.info("wrote %d models to %s", len(models), models_dir)
