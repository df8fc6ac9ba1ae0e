"""The scene's environment (table, room) as plain textured meshes, in world coordinates.

Both render backends build the same environment from these records (:mod:`sim.render` for
pyrender, :mod:`sim.photoreal` for Blender), so the two draw identical geometry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from sim.physics import FLOOR_Z_M, TABLE_THICKNESS_M
from sim.textures import table_texture
from sim.types import Environment

ROOM_HALF_SIZE_M = 2.5
ROOM_HEIGHT_M = 2.5


@dataclass(frozen=True)
class EnvMesh:
    """One textured environment surface. ``vertices`` (N, 3) float64 metres in the mesh frame,
    ``faces`` (F, 3) int, ``normals`` (N, 3) and ``uv`` (N, 2) per vertex (``uv`` repeats
    beyond [0, 1] where ``repeat``), ``image`` (H, W, 3) uint8 sRGB, ``T_world_mesh`` (4, 4)."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    uv: np.ndarray
    image: np.ndarray
    roughness: float
    T_world_mesh: np.ndarray
    repeat: bool = True
    is_wall: bool = False  # a room surface (floor or wall), seen but lighting nothing


def quad(size_x: float, size_y: float, z: float, uv_repeat: float):
    """A z-up rectangle centred on the z axis at height ``z`` and its (4, 2) uv."""
    v = np.array(
        [
            [-size_x / 2, -size_y / 2, z],
            [size_x / 2, -size_y / 2, z],
            [size_x / 2, size_y / 2, z],
            [-size_x / 2, size_y / 2, z],
        ]
    )
    return trimesh.Trimesh(v, [[0, 1, 2], [0, 2, 3]], process=False), np.array(
        [[0, 0], [uv_repeat, 0], [uv_repeat, uv_repeat], [0, uv_repeat]], float
    )


def _record(name, mesh, uv, image, roughness, T=None, is_wall=False) -> EnvMesh:
    return EnvMesh(
        name,
        np.asarray(mesh.vertices, np.float64),
        np.asarray(mesh.faces, np.int64),
        np.asarray(mesh.vertex_normals, np.float64),
        np.asarray(uv, np.float64),
        image,
        float(roughness),
        np.eye(4) if T is None else T,
        is_wall=is_wall,
    )


def environment_meshes(env: Environment) -> list[EnvMesh]:
    """The table (a slab or a plane, or none) and, for ``background == "room"``, the floor and
    four walls facing the centre, as :class:`EnvMesh` records."""
    out: list[EnvMesh] = []
    sx, sy = env.table_size_m
    if env.table_kind == "slab":
        table_img = table_texture(*env.table_texture, size=1024, clutter=env.table_clutter)
        slab = trimesh.creation.box([sx, sy, TABLE_THICKNESS_M])
        slab.apply_translation([0, 0, -TABLE_THICKNESS_M / 2])
        slab.unmerge_vertices()  # flat normals per face, not averaged over the box corners
        uv = slab.vertices[:, :2] / np.array([sx, sy]) + 0.5  # one texture over the top
        slab_mesh = trimesh.Trimesh(slab.vertices, slab.faces, process=False)
        out.append(_record("table", slab_mesh, uv, table_img, 0.8))
    elif env.table_kind != "none":
        plane, uv = quad(sx, sy, 0.0, 1.0)
        table_img = table_texture(*env.table_texture, size=1024, clutter=env.table_clutter)
        out.append(_record("table", plane, uv, table_img, 0.8))
    if env.background == "room":
        wall_img = table_texture(*env.background_texture, clutter=env.background_clutter)
        L, H = ROOM_HALF_SIZE_M, ROOM_HEIGHT_M
        floor, uv = quad(2 * L, 2 * L, FLOOR_Z_M, 2 * L)
        out.append(_record("floor", floor, uv, wall_img, 0.9, is_wall=True))
        for k in range(4):  # four walls facing the centre
            wall, uv = quad(2 * L, H, 0.0, 2 * L)
            R = trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0])  # normal -> +y
            R = trimesh.transformations.rotation_matrix(k * np.pi / 2, [0, 0, 1]) @ R
            T = R.copy()
            T[:3, 3] = [L * np.sin(k * np.pi / 2), -L * np.cos(k * np.pi / 2), FLOOR_Z_M + H / 2]
            out.append(_record(f"wall{k}", wall, uv, wall_img, 0.9, T, is_wall=True))
    return out
