"""The Blender (Cycles, through BlenderProc) render backend: the same interface and the same
ground truth as :class:`sim.render.Renderer`.

The colour image and the depth come from Cycles in a worker process
(:mod:`sim.photoreal.worker`). The masks, their pixel counts and boxes come from the pyrender
passes of the same geometry, so a Blender dataset's ground truth is made exactly as a
pyrender dataset's is. The Blender object-index pass of every frame is kept
(``last_index``) so the agreement of the two can be measured (bench/photoreal.py).
"""

from __future__ import annotations

import hashlib
import logging
import multiprocessing as mp
from dataclasses import dataclass
from importlib.util import find_spec

import numpy as np

from sim.assets import ObjectAsset
from sim.photoreal.bproc_import import PhotorealUnavailable, missing_extra_message
from sim.photoreal.payload import scene_payload
from sim.photoreal.worker import serve
from sim.render import Renderer, RenderOutput
from sim.types import Environment, Intrinsics, SceneObject

log = logging.getLogger(__name__)

DENOISERS = ("none", "intel")


@dataclass(frozen=True)
class BlenderSettings:
    """Cycles settings: ``samples`` per pixel (no adaptive stopping), ``denoiser`` ``none`` or
    ``intel`` (OpenImageDenoise), CPU ``threads`` per worker, and the pixel filter's width
    (Blackman-Harris, pixels; Blender's default 1.5)."""

    samples: int = 16
    denoiser: str = "none"
    threads: int = 1
    filter_width_px: float = 1.5


class BlenderWorkerError(RuntimeError):
    """The Blender worker failed; the message holds its traceback."""


class BlenderRenderer:
    """Renders frames of one scene at a time with Cycles, in one worker process."""

    def __init__(
        self,
        intrinsics: Intrinsics,
        settings: BlenderSettings = BlenderSettings(),
        znear_m: float = 0.05,
        zfar_m: float = 6.0,
        gl_platform: str = "egl",
    ):
        self._conn = self._proc = self._gt = self._spare = None  # close() is safe from here on
        for module in ("bpy", "blenderproc"):
            if find_spec(module) is None:
                raise PhotorealUnavailable(missing_extra_message(f"no module {module!r}"))
        self.intrinsics = intrinsics
        self.settings = settings
        self._gt = Renderer(intrinsics, gl_platform, znear_m, zfar_m, shading="pbr")
        self._znear_m, self._zfar_m = znear_m, zfar_m
        self._scenes = 0
        self._start()
        self.last_index: np.ndarray | None = None

    def _spawn(self):
        """A new worker process, sent the settings (its reply is read when it is used)."""
        ctx = mp.get_context("spawn")  # a fresh interpreter: no GL or torch state inherited
        conn, child = ctx.Pipe()
        proc = ctx.Process(target=serve, args=(child,), daemon=True, name="blender")
        proc.start()
        child.close()
        conn.send(
            (
                "init",
                {
                    "width": self.intrinsics.width,
                    "height": self.intrinsics.height,
                    "K": np.asarray(self.intrinsics.K, float),
                    "znear_m": self._znear_m,
                    "zfar_m": self._zfar_m,
                    "samples": self.settings.samples,
                    "denoiser": None if self.settings.denoiser == "none" else "INTEL",
                    "threads": self.settings.threads,
                    "filter_width_px": self.settings.filter_width_px,
                },
            )
        )
        return conn, proc

    def _start(self) -> None:
        """Makes the spare worker (or a new one) the current one, once it is initialised."""
        if self._spare is not None:
            (self._conn, self._proc), self._spare = self._spare, None
        else:
            self._conn, self._proc = self._spawn()
        self._reply("init")

    def _stop(self) -> None:
        conn, self._conn = self._conn, None
        if conn is not None:
            try:
                conn.send(("close",))
                if conn.poll(30):
                    conn.recv()
            except (EOFError, OSError):
                pass
            conn.close()
        if self._proc is not None:
            self._proc.join(timeout=30)
            if self._proc.is_alive():
                self._proc.kill()
            self._proc = None

    def _call(self, *msg):
        if self._conn is None:
            raise BlenderWorkerError("the Blender worker is closed")
        try:
            self._conn.send(msg)
        except (BrokenPipeError, ConnectionResetError) as err:
            raise BlenderWorkerError(f"the Blender worker died: {err}") from None
        return self._reply(msg[0])

    def _reply(self, what: str):
        try:
            reply = self._conn.recv()
        except (EOFError, ConnectionResetError) as err:
            code = self._proc.exitcode if self._proc is not None else None
            raise BlenderWorkerError(f"the Blender worker died (exit code {code}): {err}") from None
        if reply[0] != "ok":
            raise BlenderWorkerError(f"the Blender worker failed on {what!r}:\n{reply[1]}")
        return reply[1:]

    def set_scene(
        self, objects: list[SceneObject], assets: list[ObjectAsset], env: Environment | None = None
    ) -> None:
        """As :meth:`sim.render.Renderer.set_scene`; the worker builds the same scene.

        Each scene after the first gets a fresh worker (~5 s to start; from the second scene
        on, the next scene's worker starts while this one renders): Cycles renders a rebuilt
        scene with other noise than the same scene built in a fresh process (seen; cause not
        found), and a dataset's bytes must not depend on which scenes a process made before."""
        if self._scenes:
            self._stop()
            self._start()
            if self._spare is None:
                self._spare = self._spawn()
        self._scenes += 1
        self._gt.set_scene(objects, assets, env)
        self._call("scene", *scene_payload(objects, assets, env))
        self._frame = 0
        # Cycles' seed follows the scene's content, not the order scenes reach this process,
        # so parallel workers make the same bytes
        h = hashlib.sha256()
        for o in objects:
            h.update(o.name.encode())
            h.update(np.round(np.asarray(o.T_world_obj, float) * 1e6).astype(np.int64).tobytes())
        self._seed = int(h.hexdigest()[:7], 16)

    def render(self, T_world_cam: np.ndarray, seed: int | None = None) -> RenderOutput:
        """Cycles colour and depth, pyrender's masks (see the module docstring). ``seed``:
        Cycles' sampling seed (default: from the scene's content and the frame's number since
        :meth:`set_scene`)."""
        gt = self._gt.render(T_world_cam)
        rgb, depth_m, index = self._call(
            "render",
            np.asarray(T_world_cam, float),
            self._seed + self._frame if seed is None else seed,
        )
        self._frame += 1
        self.last_index = index
        return RenderOutput(
            rgb=rgb,
            depth_m=depth_m,
            masks=gt.masks,
            masks_visib=gt.masks_visib,
            silhouette_px=gt.silhouette_px,
            silhouette_bbox=gt.silhouette_bbox,
        )

    def close(self) -> None:
        self._stop()
        if self._spare is not None:
            (self._conn, self._proc), self._spare = self._spare, None
            self._stop()
        if self._gt is not None:
            self._gt.close()
            self._gt = None

    def __enter__(self) -> BlenderRenderer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown
            pass
