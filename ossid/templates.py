"""Object templates: renders of an object's mesh and appearance from views around it.

A template set samples view directions on a sphere (an icosphere's 42 vertices by default)
times in-plane rotations (6 by default), with the camera at ``distance_factor`` x the object
diameter, like DTOID's YCB-V templates. Each template is rendered directly at
``size`` x ``size`` with intrinsics chosen so the object's projected bounding box fills the
square (no resampling: masks, depth and pose are exact at template resolution).

Template sets are deterministic and cached on disk, keyed by the processed mesh, the texture
and the settings. A :class:`TemplateSet` is one object's templates (the online loop's
:class:`~ossid.online.labels.TemplateBank` holds the training set of each object of a stream).
"""

from __future__ import annotations

import hashlib
import logging
from dataclasses import asdict, dataclass, replace

import numpy as np

from sim.assets import ObjectAsset, cache_dir, save_npz_atomic
from sim.configlib import ConfigError
from sim.render import OBJECTS_ONLY, Renderer
from sim.transforms import invert_T, look_at, make_T
from sim.types import Intrinsics, Light, SceneObject

log = logging.getLogger(__name__)

TEMPLATE_VERSION = 1


@dataclass(frozen=True)
class TemplateConfig:
    """How templates are rendered. ``n_views``: 42 uses the icosphere's vertices, any other
    count a Fibonacci sphere. ``margin``: fraction of the square left around the object."""

    n_views: int = 42
    n_inplane: int = 6
    distance_factor: float = 1.25
    size: int = 128
    margin: float = 0.04
    ambient: float = 0.45
    headlight: float = 1.6  # intensity of a point light at the camera

    def __post_init__(self) -> None:
        for key in ("n_views", "n_inplane"):
            if getattr(self, key) < 1:
                raise ConfigError(key, getattr(self, key), "must be >= 1")
        if self.distance_factor <= 0.6:
            raise ConfigError("distance_factor", self.distance_factor, "must be > 0.6")
        if self.size < 16:
            raise ConfigError("size", self.size, "must be >= 16")
        if not 0 <= self.margin < 0.5:
            raise ConfigError("margin", self.margin, "must be in [0, 0.5)")


@dataclass
class TemplateSet:
    """N templates of one object.

    ``rgb`` (N, S, S, 3) uint8 (black outside the mask); ``mask`` (N, S, S) bool;
    ``depth_m`` (N, S, S) float32 camera z, 0 outside; ``T_cam_obj`` (N, 4, 4) metres, OpenCV
    camera; ``K`` (N, 3, 3) the intrinsics of each template image; ``view_dirs`` (N, 3) unit
    vectors from the object centre to the camera, object frame; ``inplane_deg`` (N,).
    """

    object_name: str
    rgb: np.ndarray
    mask: np.ndarray
    depth_m: np.ndarray
    T_cam_obj: np.ndarray
    K: np.ndarray
    view_dirs: np.ndarray
    inplane_deg: np.ndarray

    def __len__(self) -> int:
        return len(self.rgb)

    def closeness(self, R: np.ndarray, t: np.ndarray) -> np.ndarray:
        """(N,) how near each template is to the pose (R, t) (model to camera; higher =
        nearer): with several in-plane angles, trace(R_template^T R) (view and roll
        together); with one, the cosine between view directions (the camera direction
        -R^T t in the object frame against the template's)."""
        if len(np.unique(np.round(self.inplane_deg, 6))) > 1:
            return np.einsum("nij,ij->n", self.T_cam_obj[:, :3, :3], np.asarray(R, float))
        view = -np.asarray(R, float).T @ np.asarray(t, float)
        return self.view_dirs @ (view / max(np.linalg.norm(view), 1e-12))

    def select(self, n: int) -> np.ndarray:
        """Indices of ``n`` templates spread over the view sphere (and in-plane angles):
        deterministic farthest-point sampling, starting from template 0."""
        total = len(self)
        if n >= total:
            return np.arange(total)
        # distance between templates: angle between view directions, plus a small term for
        # the in-plane angle so equal views with other rotations are not all taken first
        cos = np.clip(self.view_dirs @ self.view_dirs.T, -1.0, 1.0)
        d_view = np.arccos(cos)
        d_inplane = np.deg2rad(
            np.abs((self.inplane_deg[:, None] - self.inplane_deg[None] + 180) % 360 - 180)
        )
        dist = d_view + 0.25 * d_inplane
        chosen = [0]
        nearest = dist[0].copy()
        for _ in range(n - 1):
            nxt = int(np.argmax(nearest))
            chosen.append(nxt)
            nearest = np.minimum(nearest, dist[nxt])
        return np.array(sorted(chosen))

    def as_tensor(self):
        """The detector's input: (N, 4, S, S) float32 torch tensor, RGB then mask, in [0, 1]."""
        import torch  # lazy: templates themselves do not need torch

        rgb = torch.from_numpy(self.rgb).permute(0, 3, 1, 2).float() / 255
        return torch.cat([rgb, torch.from_numpy(self.mask)[:, None].float()], dim=1)

    def subset(self, indices) -> TemplateSet:
        idx = np.asarray(indices)
        return TemplateSet(
            self.object_name,
            self.rgb[idx],
            self.mask[idx],
            self.depth_m[idx],
            self.T_cam_obj[idx],
            self.K[idx],
            self.view_dirs[idx],
            self.inplane_deg[idx],
        )


def view_directions(n: int) -> np.ndarray:
    """(n, 3) unit vectors covering the sphere: the icosphere's 42 vertices for n = 42, else a
    Fibonacci lattice."""
    if n == 42:
        import trimesh

        v = np.asarray(trimesh.creation.icosphere(subdivisions=1).vertices, np.float64)
        return v / np.linalg.norm(v, axis=1, keepdims=True)
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def _camera_pose(direction: np.ndarray, distance: float, inplane_deg: float) -> np.ndarray:
    """OpenCV camera pose looking at the origin from ``direction * distance``, rolled about
    its optical axis by ``inplane_deg``."""
    up = (0.0, 0.0, 1.0) if abs(direction[2]) < 0.99 else (0.0, 1.0, 0.0)
    T = look_at(direction * distance, np.zeros(3), up=up)
    a = np.deg2rad(inplane_deg)
    roll = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    return T @ make_T(roll, np.zeros(3))


def _crop_intrinsics(points_cam: np.ndarray, size: int, margin: float) -> np.ndarray:
    """Intrinsics whose image is the square around the points' projection (any focal length
    works: project with f = 1 first, then fit the square)."""
    uv = points_cam[:, :2] / points_cam[:, 2:3]
    lo, hi = uv.min(0), uv.max(0)
    centre = (lo + hi) / 2
    side = float((hi - lo).max()) / (1 - 2 * margin)
    f = size / side
    # pixel centres at integer coordinates: the square [-0.5, size - 0.5] holds the crop
    c = (size - 1) / 2 - f * centre
    return np.array([[f, 0.0, c[0]], [0.0, f, c[1]], [0.0, 0.0, 1.0]])


def render_templates(
    asset: ObjectAsset, cfg: TemplateConfig = TemplateConfig(), renderer=None
) -> TemplateSet:
    """Renders the templates of ``asset`` (its own appearance, no jitter)."""

    S = cfg.size
    own = renderer is None
    if own:
        renderer = Renderer(
            Intrinsics(S, S, np.array([[S, 0, S / 2], [0, S, S / 2], [0, 0, 1.0]])),
            znear_m=0.01,
            zfar_m=10.0,
        )
    dirs = view_directions(cfg.n_views)
    angles = np.arange(cfg.n_inplane) * 360.0 / cfg.n_inplane
    distance = cfg.distance_factor * asset.diameter_m
    rgb, mask, depth, poses, Ks, vds, ips = [], [], [], [], [], [], []
    obj = SceneObject(asset.name, 1, np.eye(4))
    try:
        for d in dirs:
            for a in angles:
                T_world_cam = _camera_pose(d, distance, a)
                T_cam_obj = invert_T(T_world_cam)
                pts = asset.vertices @ T_cam_obj[:3, :3].T + T_cam_obj[:3, 3]
                K = _crop_intrinsics(pts, S, cfg.margin)
                headlight = Light(
                    "point", tuple(T_world_cam[:3, 3]), (1.0, 1.0, 1.0), cfg.headlight * distance**2
                )
                env = replace(OBJECTS_ONLY, ambient=cfg.ambient, lights=(headlight,))
                renderer.set_intrinsics(K)
                renderer.set_scene([obj], [asset], env)
                out = renderer.render(T_world_cam)
                m = out.masks[0]
                rgb.append(np.where(m[..., None], out.rgb, 0).astype(np.uint8))
                mask.append(m)
                depth.append(np.where(m, out.depth_m, 0).astype(np.float32))
                poses.append(T_cam_obj)
                Ks.append(K)
                vds.append(d)
                ips.append(a)
    finally:
        if own:
            renderer.close()
    return TemplateSet(
        asset.name,
        np.stack(rgb),
        np.stack(mask),
        np.stack(depth),
        np.stack(poses),
        np.stack(Ks),
        np.stack(vds),
        np.array(ips),
    )


def _cache_key(asset: ObjectAsset, cfg: TemplateConfig) -> str:
    h = hashlib.sha256(
        f"{TEMPLATE_VERSION}|{asset.mesh_hash}|{sorted(asdict(cfg).items())}".encode()
    )
    h.update(hashlib.sha256(asset.texture.tobytes()).digest())
    return h.hexdigest()[:24]


def load_templates(
    asset: ObjectAsset, cfg: TemplateConfig = TemplateConfig(), use_cache: bool = True
) -> TemplateSet:
    """The template set of ``asset``, from the disk cache or rendered (then cached)."""
    path = cache_dir() / "templates" / f"{_cache_key(asset, cfg)}.npz"
    if use_cache and path.exists():
        with np.load(path) as z:
            return TemplateSet(
                asset.name,
                z["rgb"],
                z["mask"],
                z["depth_m"],
                z["T_cam_obj"],
                z["K"],
                z["view_dirs"],
                z["inplane_deg"],
            )
    ts = render_templates(asset, cfg)
    if use_cache:
        save_npz_atomic(
            path,
            compressed=True,
            rgb=ts.rgb,
            mask=ts.mask,
            depth_m=ts.depth_m,
            T_cam_obj=ts.T_cam_obj,
            K=ts.K,
            view_dirs=ts.view_dirs,
            inplane_deg=ts.inplane_deg,
        )
    return ts
