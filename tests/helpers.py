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

    from sim.assets import CollisionShape, ObjectAsset, geometry_hash, triplanar_uv
    from sim.textures import object_texture

    mesh = trimesh.creation.box(extents=extents)
    v, f = np.asarray(mesh.vertices, float), np.asarray(mesh.faces, np.int64)
    return ObjectAsset(
        name=name,
        vertices=v,
        faces=f,
        uv=triplanar_uv(v, f, False),
        texture=object_texture(name),
        collision=CollisionShape([v.copy()], float(np.prod(extents)) * 400),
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


TOP_RED, BOTTOM_BLUE = (220, 30, 30), (30, 40, 210)


def write_two_colour_mesh(folder, mesh, name: str = "obj_000001"):
    """Writes ``mesh`` (mm) as a BOP-style textured PLY ``folder/name.ply`` with
    ``comment TextureFile name.png``: a 16 x 16 texture red in its top half, blue in its
    bottom half; vertices above z = 0 map to v = 0.75 (red: row 0 is v = 1), the others to
    v = 0.25 (blue). A renderer that flips v or the image rows shows the top blue."""
    from pathlib import Path

    from PIL import Image

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    img = np.zeros((16, 16, 3), np.uint8)
    img[:8], img[8:] = TOP_RED, BOTTOM_BLUE
    Image.fromarray(img).save(folder / f"{name}.png")
    v = np.asarray(mesh.vertices, np.float64)
    uv = np.stack([np.full(len(v), 0.5), np.where(v[:, 2] > 0, 0.75, 0.25)], 1)
    props = ("x", "y", "z", "texture_u", "texture_v")
    lines = ["ply", "format ascii 1.0", f"comment TextureFile {name}.png"]
    lines += [f"element vertex {len(v)}", *[f"property float {p}" for p in props]]
    lines += [f"element face {len(mesh.faces)}", "property list uchar int vertex_indices"]
    lines += ["end_header"]
    lines += [f"{a} {b} {c} {uu} {vv}" for (a, b, c), (uu, vv) in zip(v, uv)]
    lines += [f"3 {a} {b} {c}" for a, b, c in mesh.faces]
    (folder / f"{name}.ply").write_text("\n".join(lines) + "\n")
    return folder / f"{name}.ply"


def paper_adapt(**settings):
    """The ``paper`` recipe's ``adapt:`` settings (the plain loop: no colour, support or
    carried labels, no object guard; AdaptConfig's defaults before they became the ``ossid``
    recipe's) with ``settings`` replaced: top-level fields by name, a section's fields as a
    dict (``rounds={"every": 4}``). What the loop's unit tests start from, so that each
    tests the one mechanism it turns on."""
    from dataclasses import replace

    from ossid.configs import load_named
    from ossid.run import RunConfig

    cfg = load_named(RunConfig, "paper", "recipes").adapt
    top = {}
    for key, value in settings.items():
        if isinstance(value, dict):
            top[key] = replace(getattr(cfg, key), **value)
        else:
            top[key] = value
    return replace(cfg, **top)
