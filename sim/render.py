"""Renderer adapter: pyrender offscreen (EGL by default, OSMesa selectable).

Per frame: one shaded RGB-D pass, one segmentation pass (visible masks: each pixel's nearest
surface), and one pass with the depth test off and a bitwise-OR colour logic op that gives
every object's full silhouette, ignoring occluders, on a canvas larger than the image (so
``px_count_all`` counts the part outside the image, as BOP does). Depth is camera z in metres,
0 where nothing was hit.
"""

from __future__ import annotations

import hashlib
import logging
from dataclasses import dataclass

import numpy as np

from sim.assets import ObjectAsset
from sim.pyrender_setup import UNIFORM_LOCATIONS, import_pyrender, use_our_shaders
from sim.scene_geometry import EnvMesh, environment_meshes
from sim.textures import shift_hsv
from sim.transforms import T_world_camgl_from_cv, invert_T, look_at
from sim.types import Environment, Intrinsics, SceneObject

log = logging.getLogger(__name__)

# OpenCV puts pixel (u, v)'s centre at integer coordinates, OpenGL samples pixel i at i + 0.5:
# shifting the principal point by half a pixel makes rendered pixels match K exactly
# (tests/test_render.py measures it on a tilted plane and on projected points).
GL_PIXEL_CENTRE = 0.5
OBJECTS_ONLY = Environment(
    table_size_m=(0.0, 0.0),
    table_texture=("plain", 0),
    table_kind="none",
    background="color",
    background_texture=("plain", 0),
    background_color=(0.0, 0.0, 0.0),
    ambient=0.9,
    lights=(),
)


@dataclass
class RenderOutput:
    """``rgb`` (H, W, 3) uint8; ``depth_m`` (H, W) float32 camera z; ``masks`` / ``masks_visib``:
    per scene object (same order as the objects given to :meth:`Renderer.set_scene`), (H, W) bool.

    ``silhouette_px`` / ``silhouette_bbox``: each object's full silhouette measured on a canvas
    extended beyond the image to hold every object's projection (up to one image size on each
    side; BOP's ``calc_gt_info`` also measures on an enlarged canvas), so an object cut by the
    image border keeps its true size: pixel count and ``[x, y, w, h]`` in image coordinates
    (may extend outside the image; ``[-1, -1, -1, -1]`` when empty).
    """

    rgb: np.ndarray
    depth_m: np.ndarray
    masks: list[np.ndarray]
    masks_visib: list[np.ndarray]
    silhouette_px: list[int]
    silhouette_bbox: list[list[int]]


_BIT_TABLE = ((np.arange(256)[:, None] >> np.arange(8)[None]) & 1).astype(np.int64)  # (256, 8)


def _bit_stats(bits: np.ndarray, n: int) -> tuple[list[int], list[tuple[int, int, int, int]]]:
    """Pixel counts and tight boxes ``(x, y, w, h)`` (w = 0 when empty) of the ``n`` bit
    masks packed in an (H, W, 3) uint8 image (bit k % 8 of channel k // 8), in a few passes
    over the image instead of a few per mask."""
    counts, boxes = [], []
    for c in range((n + 7) // 8):
        ch = bits[..., c]
        per_bit = np.bincount(ch.ravel(), minlength=256) @ _BIT_TABLE
        rows = np.bitwise_or.reduce(ch, axis=1)
        cols = np.bitwise_or.reduce(ch, axis=0)
        for b in range(min(8, n - 8 * c)):
            counts.append(int(per_bit[b]))
            ys = np.flatnonzero(rows & (1 << b))
            xs = np.flatnonzero(cols & (1 << b))
            if len(ys) == 0:
                boxes.append((0, 0, 0, 0))
            else:
                boxes.append(
                    (int(xs[0]), int(ys[0]), int(xs[-1] - xs[0] + 1), int(ys[-1] - ys[0] + 1))
                )
    return counts, boxes


class Renderer:
    """Renders frames of one scene at a time. Not thread-safe; one GL context per instance.

    ``shading``: ``"fast"`` (our Blinn-Phong shader) or ``"pbr"`` (pyrender's own).
    """

    def __init__(
        self,
        intrinsics: Intrinsics,
        backend: str = "egl",
        znear_m: float = 0.05,
        zfar_m: float = 6.0,
        shading: str = "pbr",
    ):
        self.pyrender = import_pyrender(backend)
        self.intrinsics = intrinsics
        self.znear_m, self.zfar_m = znear_m, zfar_m
        self._r = self.pyrender.OffscreenRenderer(intrinsics.width, intrinsics.height)
        use_our_shaders(self._r, fast_fragment=(shading == "fast"))
        self._scene = None
        self._object_nodes: list = []
        self._other_nodes: list = []
        self._assets: list[ObjectAsset] = []
        self._mesh_cache: dict[tuple, object] = {}

    def close(self) -> None:
        """Frees this renderer's GL resources and its EGL context.

        pyrender's ``delete`` (also run by its ``__del__``) calls ``eglTerminate`` on the EGL
        display that every renderer in the process shares, which breaks all other renderers:
        destroy only our own context, then disarm pyrender's teardown.
        """
        r, self._r = self._r, None
        if r is None:
            return
        UNIFORM_LOCATIONS.clear()  # program ids of this context may be reused
        platform = r._platform
        if not hasattr(platform, "_egl_display"):
            r.delete()
            return
        from OpenGL.EGL import eglDestroyContext

        platform.make_current()
        r._renderer.delete()
        eglDestroyContext(platform._egl_display, platform._egl_context)
        platform._egl_context = None
        platform._egl_display = None  # pyrender's delete_context now does nothing
        r._renderer = None
        r._platform = None

    @property
    def offscreen(self):
        """The underlying ``pyrender.OffscreenRenderer`` (for depth-only passes elsewhere)."""
        return self._r

    def set_intrinsics(self, K: np.ndarray) -> None:
        """Changes the camera matrix (same image size), e.g. per template crop."""
        self.intrinsics = Intrinsics(
            self.intrinsics.width, self.intrinsics.height, np.asarray(K, np.float64)
        )
        cam = getattr(self, "_camera", None)
        if cam is not None:
            cam.fx, cam.fy = float(K[0, 0]), float(K[1, 1])
            cam.cx, cam.cy = K[0, 2] + GL_PIXEL_CENTRE, K[1, 2] + GL_PIXEL_CENTRE

    def __del__(self) -> None:
        # pyrender's own finaliser would eglTerminate the shared display: close ours first.
        try:
            self.close()
        except Exception:  # interpreter shutdown: GL may already be gone
            pass

    def __enter__(self) -> Renderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- scene construction -------------------------------------------------------------

    def _material(self, image: np.ndarray, roughness: float, repeat: bool = False):
        pr = self.pyrender
        sampler = pr.Sampler(
            wrapS=pr.constants.GLTF.REPEAT if repeat else pr.constants.GLTF.CLAMP_TO_EDGE,
            wrapT=pr.constants.GLTF.REPEAT if repeat else pr.constants.GLTF.CLAMP_TO_EDGE,
        )
        tex = pr.Texture(source=image, source_channels="RGB", sampler=sampler)
        return pr.MetallicRoughnessMaterial(
            baseColorTexture=tex, metallicFactor=0.0, roughnessFactor=float(roughness)
        )

    def object_mesh(self, asset: ObjectAsset, hsv_shift=(0.0, 0.0, 0.0)):
        """The pyrender mesh of ``asset`` (unmerged corners, smooth normals, textured)."""
        # Keyed by the processed mesh and its texture: the same name at another face budget
        # or appearance is another mesh.
        key = (
            asset.name,
            asset.mesh_hash,
            hashlib.sha1(asset.texture.tobytes()).hexdigest(),
            tuple(hsv_shift),
        )
        if key not in self._mesh_cache:
            tm = asset.trimesh()
            corners = asset.faces.reshape(-1)
            prim = self.pyrender.Primitive(
                positions=asset.vertices[corners].astype(np.float32),
                normals=np.asarray(tm.vertex_normals)[corners].astype(np.float32),
                texcoord_0=asset.uv.astype(np.float32),
                indices=np.arange(len(corners), dtype=np.uint32).reshape(-1, 3),
                material=self._material(shift_hsv(asset.texture, hsv_shift), asset.roughness),
            )
            if len(self._mesh_cache) > 256:
                self._mesh_cache.clear()
            self._mesh_cache[key] = self.pyrender.Mesh([prim])
        return self._mesh_cache[key]

    def _textured(self, m: EnvMesh):
        prim = self.pyrender.Primitive(
            positions=m.vertices.astype(np.float32),
            normals=m.normals.astype(np.float32),
            texcoord_0=m.uv.astype(np.float32),
            indices=m.faces.astype(np.uint32),
            material=self._material(m.image, m.roughness, repeat=m.repeat),
        )
        return self.pyrender.Mesh([prim])

    def set_scene(
        self, objects: list[SceneObject], assets: list[ObjectAsset], env: Environment | None = None
    ) -> None:
        """Builds the render scene for ``objects`` (posed by their ``T_world_obj``).

        ``env=None`` renders the objects alone on black, lit by ambient light only (mask and
        depth checks; templates bring their own lights).
        """
        pr = self.pyrender
        if env is None:
            env = OBJECTS_ONLY
        bg = list(env.background_color) + [1.0]
        scene = pr.Scene(ambient_light=[env.ambient] * 3, bg_color=bg)
        self._object_nodes = [
            scene.add(self.object_mesh(a, o.hsv_shift), pose=o.T_world_obj)
            for o, a in zip(objects, assets)
        ]
        self._assets = list(assets)
        self._poses = [o.T_world_obj for o in objects]
        others = [
            scene.add(self._textured(m), pose=m.T_world_mesh) for m in environment_meshes(env)
        ]
        for light in env.lights:
            if light.kind == "point":  # only its position matters
                T_gl = np.eye(4)
                T_gl[:3, 3] = light.position_m
                node = pr.PointLight(color=light.color, intensity=light.intensity)
            else:  # shines along its -z, like a GL camera, towards the world origin
                T_gl = T_world_camgl_from_cv(look_at(np.array(light.position_m), np.zeros(3)))
                node = pr.DirectionalLight(color=light.color, intensity=light.intensity)
            scene.add(node, pose=T_gl)
        K = self.intrinsics.K
        self._camera = pr.IntrinsicsCamera(
            K[0, 0],
            K[1, 1],
            K[0, 2] + GL_PIXEL_CENTRE,
            K[1, 2] + GL_PIXEL_CENTRE,
            znear=self.znear_m,
            zfar=self.zfar_m,
        )
        self._cam_node = scene.add(self._camera, pose=np.eye(4))
        self._other_nodes = others
        self._seg_map = {n: (i + 1, 0, 0) for i, n in enumerate(self._object_nodes)}
        for n in others:
            self._seg_map[n] = (0, 0, 0)  # occludes, but is background
        self._scene = scene
        self._r._renderer._sorted_mesh_nodes = self._front_to_back  # this renderer only

    # --- rendering ----------------------------------------------------------------------

    def render(self, T_world_cam: np.ndarray) -> RenderOutput:
        """Renders the current scene from OpenCV camera pose ``T_world_cam`` (metres)."""
        assert self._scene is not None, "set_scene first"
        pr = self.pyrender
        self._scene.set_pose(self._cam_node, T_world_camgl_from_cv(T_world_cam))
        # Back faces are culled in every pass alike (our meshes have consistent winding), so
        # images and masks always agree; culling saves ~30% of the shading time.
        rgb, depth = self._r.render(self._scene)
        ids = self._render_colour(pr.RenderFlags.SEG, self._seg_map)[..., 0]
        masks_visib = [ids == (i + 1) for i in range(len(self._object_nodes))]
        masks, silhouette_px, silhouette_bbox = self._full_masks(T_world_cam)
        # The full masks are rasterised alone on a padded canvas: an edge pixel can fall in
        # the visible pass but not there (seen: 7 of 2000 held-out masks, 1 pixel each). The
        # BOP invariant mask_visib <= mask must hold exactly (tests/test_generate.py).
        masks_visib = [v & m for v, m in zip(masks_visib, masks)]
        return RenderOutput(
            rgb=np.ascontiguousarray(rgb),
            depth_m=depth.astype(np.float32),
            masks=masks,
            masks_visib=masks_visib,
            silhouette_px=silhouette_px,
            silhouette_bbox=silhouette_bbox,
        )

    def _front_to_back(self, scene) -> list:
        """Draw order: objects nearest first, then table and room. pyrender draws back to front,
        so every covered fragment of the walls and table was shaded; front to back lets the
        rasteriser's early depth test skip them (~20% of the shading pass here). The order is
        fixed, not set-iteration order, so coplanar ties always resolve the same way."""
        cam = scene.get_pose(scene.main_camera_node)[:3, 3]
        dist = [float(np.linalg.norm(scene.get_pose(n)[:3, 3] - cam)) for n in self._object_nodes]
        order = sorted(range(len(self._object_nodes)), key=lambda i: (dist[i], i))
        return [self._object_nodes[i] for i in order] + list(self._other_nodes)

    def _canvas_padding(self, T_world_cam: np.ndarray) -> tuple[int, int, int, int]:
        """Pixels to add (left, top, right, bottom) so the canvas holds every object's whole
        projection, at most one image size on each side."""
        w, h = self.intrinsics.width, self.intrinsics.height
        K = self.intrinsics.K
        T_cam_world = invert_T(T_world_cam)
        lo, hi = np.array([0.0, 0.0]), np.array([float(w), float(h)])
        for asset, T_world_obj in zip(self._assets, self._poses):
            T = T_cam_world @ T_world_obj
            pts = asset.vertices @ T[:3, :3].T + T[:3, 3]
            if pts[:, 2].max() <= self.znear_m:
                continue  # behind the camera: nothing to measure
            if pts[:, 2].min() <= self.znear_m:  # straddles the near plane: widest canvas
                return w, h, w, h
            uv = pts[:, :2] / pts[:, 2:3] * [K[0, 0], K[1, 1]] + K[:2, 2]
            lo = np.minimum(lo, np.floor(uv.min(0)) - 1)
            hi = np.maximum(hi, np.ceil(uv.max(0)) + 2)
        left, top = (int(np.clip(-v, 0, m)) for v, m in zip(lo, (w, h)))
        right, bottom = (int(np.clip(v - m, 0, m)) for v, m in zip(hi, (w, h)))
        return left, top, right, bottom

    def _render_colour(self, flags, seg_node_map=None) -> np.ndarray:
        """A pyrender pass that reads back only the colour buffer, (H, W, 3) uint8.

        pyrender always reads and linearises the depth buffer too (~4 ms per 640x480 pass on
        this CPU); the mask passes do not need it.
        """
        from OpenGL import GL

        renderer = self._r._renderer

        def read_colour(_scene, _flags):
            w, h = renderer._main_fb_dims
            # Single-sampled (see import_pyrender), so it can be read without a resolve blit.
            GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, renderer._main_fb_ms)
            GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
            buf = GL.glReadPixels(0, 0, w, h, GL.GL_RGB, GL.GL_UNSIGNED_BYTE)
            return np.frombuffer(buf, np.uint8).reshape(h, w, 3)[::-1], None

        renderer._read_main_framebuffer = read_colour  # this renderer, this call only
        try:
            return self._r.render(self._scene, flags=flags, seg_node_map=seg_node_map)[0]
        finally:
            del renderer._read_main_framebuffer

    def _full_masks(
        self, T_world_cam: np.ndarray
    ) -> tuple[list[np.ndarray], list[int], list[list[int]]]:
        """Every object's full silhouette, 24 objects per pass, on a canvas padded to hold them.

        A segmentation pass with the depth test off and the colour logic op set to OR: object
        k writes bit k % 8 of channel k // 8, so overlapping silhouettes keep each other's bits.
        Same rasteriser, same pixels as the visible-mask pass, one pass instead of one per object.
        Returns the image-sized masks and the canvas pixel counts and boxes.
        """
        from OpenGL import GL

        pr = self.pyrender
        renderer = self._r._renderer
        configure = renderer._configure_forward_pass_viewport

        def configure_or_pass(flags):
            configure(flags)
            GL.glDisable(GL.GL_DEPTH_TEST)
            GL.glEnable(GL.GL_COLOR_LOGIC_OP)
            GL.glLogicOp(GL.GL_OR)

        w, h = self.intrinsics.width, self.intrinsics.height
        cam, K = self._camera, self.intrinsics.K
        left, top, right, bottom = self._canvas_padding(T_world_cam)
        masks: list[np.ndarray] = []
        counts: list[int] = []
        boxes: list[list[int]] = []
        renderer._configure_forward_pass_viewport = configure_or_pass  # this renderer only
        cam.cx, cam.cy = K[0, 2] + GL_PIXEL_CENTRE + left, K[1, 2] + GL_PIXEL_CENTRE + top
        self._r.viewport_width, self._r.viewport_height = w + left + right, h + top + bottom
        try:
            for start in range(0, len(self._object_nodes), 24):
                group = self._object_nodes[start : start + 24]
                seg_map = {}
                for k, node in enumerate(group):
                    color = [0, 0, 0]
                    color[k // 8] = 1 << (k % 8)
                    seg_map[node] = tuple(color)
                bits = self._render_colour(pr.RenderFlags.SEG, seg_map)
                image = bits[top : top + h, left : left + w]
                masks += [(image[..., k // 8] & (1 << (k % 8))) > 0 for k in range(len(group))]
                n, b = _bit_stats(bits, len(group))
                counts += n
                boxes += [
                    [x - left, y - top, bw, bh] if bw > 0 else [-1, -1, -1, -1]
                    for x, y, bw, bh in b
                ]
        finally:
            del renderer._configure_forward_pass_viewport
            GL.glDisable(GL.GL_COLOR_LOGIC_OP)
            cam.cx, cam.cy = K[0, 2] + GL_PIXEL_CENTRE, K[1, 2] + GL_PIXEL_CENTRE
            self._r.viewport_width, self._r.viewport_height = w, h
        return masks, counts, boxes
