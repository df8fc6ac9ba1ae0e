"""A depth-only renderer of a dataset's models at given poses (pseudo-labels and VSD)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from sim.render import GL_PIXEL_CENTRE, Renderer
from sim.transforms import T_world_camgl_from_cv
from sim.types import Intrinsics


class PyrenderDepthRenderer:
    """Depth-only offscreen renders of object models with pyrender (EGL by default).

    One GL context for the renderer's lifetime (creating one is slow: reuse the renderer for
    a whole evaluation, and :meth:`close` it, or use it as a context manager). Meshes are
    uploaded once; both faces of every triangle are drawn (a depth sensor sees back faces
    through holes). Pixel centres match ``K`` exactly (the half-pixel shift of
    ``sim/render.py``). ``models``: obj_id -> an object with ``vertices_mm`` (N, 3) and
    ``faces`` (F, 3), e.g. :class:`sim.bop.ObjectModel`.
    """

    def __init__(
        self,
        models: Mapping[int, object] | None = None,
        backend: str = "egl",
        znear_mm: float = 10.0,
        zfar_mm: float = 10000.0,
    ):
        self.backend = backend
        self.znear_mm, self.zfar_mm = float(znear_mm), float(zfar_mm)
        self._geometry: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for obj_id, m in (models or {}).items():
            self.add_model(obj_id, m.vertices_mm, m.faces)
        self._gl = None  # sim.render.Renderer: owns the GL context and its safe teardown
        self._scene = None
        self._nodes: dict[int, object] = {}

    def add_model(self, obj_id: int, vertices_mm, faces) -> None:
        v = np.asarray(vertices_mm, dtype=np.float64).reshape(-1, 3)
        f = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        if len(f) == 0:
            raise ValueError(f"model {obj_id}: no faces, cannot render its depth for VSD")
        self._geometry[int(obj_id)] = (v, f)

    def _setup(self, K: np.ndarray, shape: tuple[int, int]) -> None:
        h, w = shape
        self._gl = Renderer(
            Intrinsics(w, h, K), self.backend, self.znear_mm / 1e3, self.zfar_mm / 1e3
        )
        pr = self._gl.pyrender
        self._scene = pr.Scene(bg_color=[0.0, 0.0, 0.0, 1.0])
        self._camera = pr.IntrinsicsCamera(1.0, 1.0, 0.0, 0.0, self.znear_mm, self.zfar_mm)
        self._scene.add(self._camera, pose=T_world_camgl_from_cv(np.eye(4)))

    def _node(self, obj_id: int):
        if obj_id not in self._nodes:
            import trimesh

            if obj_id not in self._geometry:
                raise KeyError(f"no model for obj_id {obj_id} in the depth renderer")
            pr = self._gl.pyrender
            v, f = self._geometry[obj_id]
            mesh = pr.Mesh.from_trimesh(trimesh.Trimesh(v, f, process=False), smooth=False)
            self._nodes[obj_id] = self._scene.add(mesh)
        return self._nodes[obj_id]

    def render(self, obj_id: int, R, t_mm, K, shape: tuple[int, int]) -> np.ndarray:
        """Depth (H, W) float32 in mm of model ``obj_id`` at ``(R, t_mm)``, 0 where empty."""
        K = np.asarray(K, dtype=np.float64).reshape(3, 3)
        h, w = int(shape[0]), int(shape[1])
        if self._gl is None:
            self._setup(K, (h, w))
        node = self._node(int(obj_id))
        for other in self._nodes.values():
            other.mesh.is_visible = other is node
        T = np.eye(4)
        T[:3, :3] = np.asarray(R, dtype=np.float64).reshape(3, 3)
        T[:3, 3] = np.asarray(t_mm, dtype=np.float64).reshape(3)
        self._scene.set_pose(node, T)
        cam = self._camera
        cam.fx, cam.fy = float(K[0, 0]), float(K[1, 1])
        cam.cx, cam.cy = K[0, 2] + GL_PIXEL_CENTRE, K[1, 2] + GL_PIXEL_CENTRE
        r = self._gl.offscreen
        r.viewport_width, r.viewport_height = w, h
        flags = self._gl.pyrender.RenderFlags
        depth = r.render(self._scene, flags=flags.DEPTH_ONLY | flags.SKIP_CULL_FACES)
        return np.asarray(depth, dtype=np.float32)

    def close(self) -> None:
        """Frees the GL context (the renderer can be used again: it makes a new one)."""
        gl, self._gl = self._gl, None
        self._scene, self._nodes = None, {}
        if gl is not None:
            gl.close()

    def __enter__(self) -> PyrenderDepthRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
