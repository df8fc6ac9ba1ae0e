"""What the pose estimator knows about an object: a coloured, oriented surface sample of its
mesh, its templates, and derived features cached per object (FPFH, SIFT of the templates).

Everything here comes from the object's mesh and appearance (what a robot is given), never
from a scene's ground truth. Lengths in metres, object frame.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ossid.templates import TemplateConfig, TemplateSet, load_templates
from sim.assets import ObjectAsset, load_object
from sim.bop import model_names

log = logging.getLogger(__name__)


@dataclass
class PoseObject:
    """``points_m`` (N, 3) surface samples, ``normals`` (N, 3) outward unit normals,
    ``colors`` (N, 3) float RGB in [0, 1] from the texture, ``diameter_m``; ``templates`` the
    object's template set (appearance hypotheses); ``cache`` per-object derived features."""

    name: str
    points_m: np.ndarray
    normals: np.ndarray
    colors: np.ndarray
    diameter_m: float
    templates: TemplateSet | None = None
    symmetries_continuous: list[dict] = field(default_factory=list)
    cache: dict = field(default_factory=dict, repr=False)


def sample_surface(
    asset: ObjectAsset, n_points: int, seed: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(points (n, 3) m, outward normals (n, 3), colours (n, 3) in [0, 1]) sampled uniformly
    by area over the mesh; colours looked up in the texture atlas at the barycentric uv.
    Deterministic for a given seed."""
    import trimesh

    mesh = trimesh.Trimesh(asset.vertices, asset.faces, process=False)
    rng = np.random.default_rng(seed)
    area = mesh.area_faces
    face = rng.choice(len(area), size=n_points, p=area / area.sum())
    # uniform barycentric samples on each chosen triangle
    r1, r2 = rng.random(n_points), rng.random(n_points)
    s = np.sqrt(r1)
    bary = np.stack([1 - s, s * (1 - r2), s * r2], axis=1)
    tri = asset.vertices[asset.faces[face]]  # (n, 3, 3)
    points = np.einsum("nk,nkd->nd", bary, tri)
    normals = mesh.face_normals[face]
    uv = np.einsum("nk,nkd->nd", bary, asset.uv.reshape(-1, 3, 2)[face])
    h, w = asset.texture.shape[:2]
    px = np.clip((uv[:, 0] % 1.0) * (w - 1), 0, w - 1).round().astype(int)
    py = np.clip((1 - uv[:, 1] % 1.0) * (h - 1), 0, h - 1).round().astype(int)
    colors = asset.texture[py, px].astype(np.float64) / 255.0
    return points, normals, colors


def make_pose_object(
    asset: ObjectAsset,
    n_points: int = 2000,
    templates: TemplateSet | None = None,
    template_cfg: TemplateConfig | None = None,
    with_templates: bool = True,
) -> PoseObject:
    """Builds the estimator's view of an object (templates rendered or read from the cache)."""
    points, normals, colors = sample_surface(asset, n_points)
    if templates is None and with_templates:
        templates = load_templates(asset, template_cfg or TemplateConfig(n_inplane=1))
    return PoseObject(
        name=asset.name,
        points_m=points,
        normals=normals,
        colors=colors,
        diameter_m=asset.diameter_m,
        templates=templates,
        symmetries_continuous=list(asset.symmetries_continuous),
    )


@dataclass
class ObjectCache:
    """Pose objects by obj_id, built once from the dataset's model names."""

    names: dict[int, str]
    objects: dict[int, PoseObject]

    @classmethod
    def for_dataset(cls, root: str | Path) -> ObjectCache:
        return cls(model_names(root), {})

    def get(self, obj_id: int) -> PoseObject:
        if obj_id not in self.objects:
            if obj_id not in self.names:
                raise ValueError(f"object {obj_id} has no name in models_names.json")
            self.objects[obj_id] = make_pose_object(load_object(self.names[obj_id]))
        return self.objects[obj_id]
