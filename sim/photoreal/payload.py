"""A scene as the plain records the Blender worker builds it from (numpy arrays, numbers,
strings: what a pipe carries), from the same objects, assets and environment the pyrender
renderer draws.

Light units: pyrender's point-light intensity I (candela-like, falls off as 1 / d^2) is a
Blender point light of 4 pi I watts (both give a diffuse surface the irradiance I / d^2); a
directional light's intensity (lux-like) is a Blender sun's strength in W / m^2; pyrender's
ambient term is a uniform world of that colour (the irradiance of an unoccluded surface).
"""

from __future__ import annotations

import numpy as np

from sim.assets import ObjectAsset
from sim.render import OBJECTS_ONLY
from sim.scene_geometry import environment_meshes
from sim.textures import shift_hsv
from sim.transforms import T_world_camgl_from_cv, look_at
from sim.types import Environment, SceneObject


def object_records(objects: list[SceneObject], assets: list[ObjectAsset]) -> list[dict]:
    """One record per object: merged vertices, faces, the texture's uv per face corner,
    smooth shading, the texture with the scene's appearance jitter applied, its pose."""
    return [
        {
            "name": o.name,
            "vertices": a.vertices,
            "faces": a.faces,
            "uv_corners": a.uv,
            "smooth": True,
            "image": shift_hsv(a.texture, o.hsv_shift),
            "roughness": float(a.roughness),
            "repeat": False,
            "T_world_mesh": o.T_world_obj,
        }
        for o, a in zip(objects, assets)
    ]


def environment_records(env: Environment) -> list[dict]:
    """Table and room surfaces (:func:`sim.scene_geometry.environment_meshes`), flat-shaded."""
    return [
        {
            "name": m.name,
            "vertices": m.vertices,
            "faces": m.faces,
            "uv_corners": m.uv[m.faces].reshape(-1, 2),
            "smooth": False,
            "image": m.image,
            "roughness": m.roughness,
            "repeat": m.repeat,
            "T_world_mesh": m.T_world_mesh,
            "is_wall": m.is_wall,
        }
        for m in environment_meshes(env)
    ]


def light_records(env: Environment) -> list[dict]:
    """One record per light: Blender type (``POINT`` or ``SUN``), energy (W or W / m^2, see
    the module docstring), colour, position (metres, world) and a sun's rotation (3, 3)."""
    out = []
    for light in env.lights:
        if light.kind == "point":
            rec = {"type": "POINT", "energy": 4.0 * np.pi * light.intensity}
        else:  # shines along its -z towards the world origin, as in pyrender
            T = T_world_camgl_from_cv(look_at(np.array(light.position_m), np.zeros(3)))
            rec = {"type": "SUN", "energy": float(light.intensity), "R_world_light": T[:3, :3]}
        rec.update(color=tuple(light.color), location_m=tuple(light.position_m), radius_m=0.05)
        out.append(rec)
    return out


def srgb_to_linear(c: float) -> float:
    """The sRGB transfer function's inverse, for one value in [0, 1]."""
    c = float(c)
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def scene_payload(
    objects: list[SceneObject], assets: list[ObjectAsset], env: Environment | None
) -> tuple[list[dict], list[dict], dict]:
    """``(meshes, lights, world)`` for the worker's ``scene`` message. Objects come first, so
    mesh index i + 1 in the worker's index pass is scene object i."""
    env = OBJECTS_ONLY if env is None else env
    meshes = object_records(objects, assets) + environment_records(env)
    world = {
        "ambient_rgb": (float(env.ambient),) * 3,
        # pyrender clears to this display (sRGB) value; Blender's world colours are linear
        "background_rgb": tuple(srgb_to_linear(c) for c in env.background_color),
    }
    return meshes, light_records(env), world
