"""Shared test helpers."""

from __future__ import annotations

import numpy as np


def assert_close(actual, expected, atol: float = 1e-6, what: str = "value") -> None:
    """Asserts ``|actual - expected| <= atol`` everywhere, reporting the worst difference."""
    a = np.asarray(actual, dtype=np.float64)
    b = np.asarray(expected, dtype=np.float64)
    assert a.shape == b.shape or b.size == 1, f"{what}: shape {a.shape} != {b.shape}"
    diff = np.abs(a - b)
    worst = float(diff.max()) if diff.size else 0.0
    if worst > atol:
        idx = np.unravel_index(int(np.argmax(diff)), diff.shape) if diff.ndim else ()
        raise AssertionError(
            f"{what}: worst difference {worst:.3g} > atol {atol:.3g} at index {idx} "
            f"(actual {a[idx] if a.ndim else a}, expected {b[idx] if b.ndim and b.size > 1 else b})"
        )


def box_asset(extents=(0.05, 0.05, 0.05), name: str = "test/box"):
    """A textured box ObjectAsset built by hand (no cache, no files): metres, centred."""
    import trimesh

    from sim.assets import ObjectAsset, geometry_hash, triplanar_uv
    from sim.textures import object_texture

    mesh = trimesh.creation.box(extents=extents)
    v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)
    return ObjectAsset(
        name=name,
        vertices=v,
        faces=f,
        uv=triplanar_uv(v, f, False),
        texture=object_texture(name),
        collision_parts=[v.copy()],
        mass_kg=float(np.prod(extents)) * 400,
        roughness=0.6,
        geometry_hash=geometry_hash(v, f),
    )


def black_environment(table_kind: str = "none", table_size_m=(2.0, 2.0)):
    """An Environment with no lights but ambient, black background, an optional plain table."""
    from sim.types import Environment

    return Environment(
        table_size_m=table_size_m,
        table_texture=("plain", 0),
        table_kind=table_kind,
        background="color",
        background_texture=("plain", 0),
        background_color=(0.0, 0.0, 0.0),
        ambient=0.8,
        lights=(),
    )
