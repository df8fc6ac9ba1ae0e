"""The Blender worker process: builds a scene with BlenderProc's API and renders it with
Cycles. It runs apart from the caller (:class:`sim.photoreal.BlenderRenderer` starts it), so
Blender's memory, its crash at exit and its process-wide settings stay out of the caller.

Messages over one pipe, each a tuple (requests from the caller, replies ``("ok", ...)`` or
``("error", traceback)``):

- ``("init", settings)``: image size, ``K`` (OpenCV, pixels), clip range, samples, denoiser,
  threads;
- ``("scene", meshes, lights, world)``: :func:`sim.photoreal.payload.scene_payload`'s records;
- ``("render", T_world_cam, seed)``: OpenCV camera-to-world (metres) -> ``rgb`` (H, W, 3)
  uint8, ``depth_m`` (H, W) float32 camera z (0 where nothing is hit), ``index`` (H, W) int32
  (1 + the mesh's index in the scene message, 0 for none);
- ``("close",)``: replies, then ends the process with ``os._exit`` (Blender crashes in its
  own exit handlers once BlenderProc is loaded).

Only this module (and :mod:`sim.photoreal.bproc_import`, which it calls) imports ``bpy``, and
only inside the worker process: importing the module elsewhere (it is the spawn target)
loads no Blender.
"""

from __future__ import annotations

import os
import shutil
import signal
import sys
import tempfile
import traceback
from pathlib import Path

import numpy as np
from PIL import Image

from sim.photoreal.bproc_import import import_blenderproc
from sim.transforms import T_world_camgl_from_cv


class BlenderScene:
    """BlenderProc state of one worker: settings, then one scene at a time."""

    def __init__(self, settings: dict):
        self.bproc = import_blenderproc()
        import bpy

        self.bpy = bpy
        self.settings = settings
        from blenderproc.python.utility.Utility import Utility

        shm = "/dev/shm" if os.path.isdir("/dev/shm") else None
        self.tmp = Path(tempfile.mkdtemp(prefix="ossid_blender_", dir=shm))
        Utility.temp_dir = str(self.tmp)
        bproc = self.bproc
        w, h = settings["width"], settings["height"]
        bproc.camera.set_intrinsics_from_K_matrix(
            np.asarray(settings["K"], float), w, h, settings["znear_m"], settings["zfar_m"]
        )
        bproc.renderer.set_max_amount_of_samples(int(settings["samples"]))
        bproc.renderer.set_noise_threshold(0.0)  # every pixel gets all its samples
        bproc.renderer.set_denoiser(settings["denoiser"])
        bproc.renderer.set_cpu_threads(int(settings["threads"]))
        bproc.renderer.set_output_format(
            file_format="PNG", color_depth=8, view_transform="Standard"
        )
        bproc.renderer.enable_depth_output(activate_antialiasing=False)
        scene = bpy.context.scene
        scene.cycles.filter_width = float(settings["filter_width_px"])
        bpy.context.view_layer.use_pass_object_index = True
        self._index_output()

    def _index_output(self) -> None:
        """The object-index pass to an EXR file (BlenderProc's own segmentation output
        renumbers every object; the caller's numbering is kept here)."""
        tree = self.bpy.context.scene.node_tree
        layer = next(n for n in tree.nodes if n.bl_idname == "CompositorNodeRLayers")
        out = tree.nodes.new("CompositorNodeOutputFile")
        out.base_path = str(self.tmp)
        out.format.file_format = "OPEN_EXR"
        out.format.color_depth = "32"
        out.file_slots.values()[0].path = "index_"
        combine = tree.nodes.new("CompositorNodeCombineColor")
        combine.mode = "HSV"
        tree.links.new(layer.outputs["IndexOB"], combine.inputs[2])
        tree.links.new(combine.outputs["Image"], out.inputs["Image"])

    # --- scene --------------------------------------------------------------------------

    def clear(self) -> None:
        """Removes every data block but the camera (BlenderProc's ``clean_up``), so the next
        scene's names, and so its bytes, do not depend on the scenes before it."""
        self.bproc.clean_up(clean_up_camera=False)

    def _image(self, name: str, rgb: np.ndarray):
        h, w = rgb.shape[:2]
        img = self.bpy.data.images.new(name, w, h, alpha=False)
        rgba = np.ones((h, w, 4), np.float32)
        rgba[..., :3] = rgb[::-1].astype(np.float32) / 255.0  # Blender's rows run bottom-up
        img.pixels.foreach_set(rgba.ravel())
        img.pack()
        return img

    def _mesh(self, index: int, rec: dict):
        bproc = self.bproc
        obj = bproc.object.create_with_empty_mesh(f"{index:03d}_{rec['name']}")
        mesh = obj.get_mesh()
        v = np.asarray(rec["vertices"], np.float32)
        f = np.asarray(rec["faces"], np.int32)
        mesh.vertices.add(len(v))
        mesh.vertices.foreach_set("co", v.ravel())
        mesh.loops.add(3 * len(f))
        mesh.loops.foreach_set("vertex_index", f.ravel())
        mesh.polygons.add(len(f))
        mesh.polygons.foreach_set("loop_start", np.arange(0, 3 * len(f), 3, dtype=np.int32))
        mesh.polygons.foreach_set("loop_total", np.full(len(f), 3, np.int32))
        uv = mesh.uv_layers.new(name="UVMap")
        uv.data.foreach_set("uv", np.asarray(rec["uv_corners"], np.float32).ravel())
        mesh.update()
        mesh.polygons.foreach_set("use_smooth", np.full(len(f), rec["smooth"], bool))
        mat = bproc.material.create(f"mat_{index:03d}")
        img = self._image(f"tex_{index:03d}", np.asarray(rec["image"], np.uint8))
        mat.set_principled_shader_value("Base Color", img)
        tex = next(n for n in mat.nodes if n.bl_idname == "ShaderNodeTexImage")
        tex.extension = "REPEAT" if rec["repeat"] else "EXTEND"
        mat.set_principled_shader_value("Roughness", float(rec["roughness"]))
        mat.set_principled_shader_value("Metallic", 0.0)
        obj.add_material(mat)
        obj.set_local2world_mat(np.asarray(rec["T_world_mesh"], float))
        obj.blender_obj.pass_index = index + 1
        if rec.get("is_wall"):  # seen by the camera, but lights the scene no differently
            b = obj.blender_obj
            b.visible_diffuse = b.visible_glossy = b.visible_shadow = False
            b.visible_transmission = b.visible_volume_scatter = False
        return obj

    def set_scene(self, meshes: list[dict], lights: list[dict], world: dict) -> None:
        bproc = self.bproc
        self.clear()
        for i, rec in enumerate(meshes):
            self._mesh(i, rec)
        for k, rec in enumerate(lights):
            light = bproc.types.Light(light_type=rec["type"], name=f"light_{k}")
            light.set_color(list(rec["color"]))
            light.set_energy(float(rec["energy"]))
            light.set_location(list(rec["location_m"]))
            if rec["type"] == "SUN":
                light.set_rotation_mat(np.asarray(rec["R_world_light"], float))
            else:  # a sun's softness is its angle; a point light's, its radius
                light.blender_obj.data.shadow_soft_size = float(rec.get("radius_m", 0.05))
        self._world(world["ambient_rgb"], world["background_rgb"])

    def _world(self, ambient_rgb, background_rgb) -> None:
        """The world lights every surface with ``ambient_rgb`` (pyrender's ambient term: an
        unoccluded diffuse surface receives the same) while camera rays see ``background_rgb``
        (pyrender's clear colour)."""
        bpy = self.bpy
        if bpy.context.scene.world is None:
            bpy.context.scene.world = bpy.data.worlds.new("World")
        world = bpy.context.scene.world
        world.use_nodes = True
        nodes, links = world.node_tree.nodes, world.node_tree.links
        for n in list(nodes):
            nodes.remove(n)
        light = nodes.new("ShaderNodeBackground")
        light.inputs["Color"].default_value = (*ambient_rgb, 1.0)
        seen = nodes.new("ShaderNodeBackground")
        seen.inputs["Color"].default_value = (*background_rgb, 1.0)
        path = nodes.new("ShaderNodeLightPath")
        mix = nodes.new("ShaderNodeMixShader")
        links.new(path.outputs["Is Camera Ray"], mix.inputs["Fac"])
        links.new(light.outputs["Background"], mix.inputs[1])
        links.new(seen.outputs["Background"], mix.inputs[2])
        out = nodes.new("ShaderNodeOutputWorld")
        links.new(mix.outputs["Shader"], out.inputs["Surface"])

    # --- render -------------------------------------------------------------------------

    def _exr(self, path: Path) -> np.ndarray:
        """Channel 0 of an EXR file, (H, W) float32, rows top-down, read through Blender."""
        img = self.bpy.data.images.load(str(path))
        try:
            w, h = img.size
            px = np.empty(w * h * 4, np.float32)
            img.pixels.foreach_get(px)
            return px.reshape(h, w, 4)[::-1, :, 0].copy()
        finally:
            self.bpy.data.images.remove(img)

    def render(self, T_world_cam: np.ndarray, seed: int):
        bproc = self.bproc
        bproc.utility.reset_keyframes()
        # Blender's camera looks down its -z with y up, as OpenGL's
        bproc.camera.add_camera_pose(T_world_camgl_from_cv(np.asarray(T_world_cam, float)))
        self.bpy.context.scene.cycles.seed = int(seed) % (2**31)
        for p in self.tmp.iterdir():
            if p.is_file():
                p.unlink()
        bproc.renderer.render(output_dir=str(self.tmp), output_key=None, return_data=False)
        rgb = np.asarray(Image.open(self.tmp / "rgb_0000.png").convert("RGB"), np.uint8)
        depth = self._exr(self.tmp / "depth_0000.exr")
        depth[~np.isfinite(depth) | (depth > 1e9)] = 0.0  # nothing hit
        index = np.rint(self._exr(self.tmp / "index_0000.exr")).astype(np.int32)
        return rgb.copy(), depth.astype(np.float32), index

    def close(self) -> None:
        shutil.rmtree(self.tmp, ignore_errors=True)


def serve(conn) -> None:
    """The worker's loop (the target of the spawned process)."""
    scene = None
    # the caller's process may end with this one still alive (multiprocessing terminates its
    # daemon children): leave through ``finally``, which removes the frame files
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    if not os.environ.get("OSSID_BLENDER_VERBOSE"):  # Blender prints every sample on fd 1
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
    try:
        while True:
            msg = conn.recv()
            try:
                if msg[0] == "init":
                    scene = BlenderScene(msg[1])
                    conn.send(("ok",))
                elif msg[0] == "scene":
                    scene.set_scene(*msg[1:])
                    conn.send(("ok",))
                elif msg[0] == "render":
                    conn.send(("ok", *scene.render(*msg[1:])))
                elif msg[0] == "close":
                    break
                else:
                    conn.send(("error", f"unknown message {msg[0]!r}"))
            except Exception:
                conn.send(("error", traceback.format_exc()))
    except EOFError:  # the caller went away
        pass
    finally:
        if scene is not None:
            scene.close()
        try:
            conn.send(("ok",))
            conn.close()
        except OSError:
            pass
        os._exit(0)
