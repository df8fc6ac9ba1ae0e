"""pyrender set up for this project's renderers: the GL platform chosen before OpenGL
loads, single-sample rendering, memoised uniform lookups, and our vertex (and optional fast
fragment) shaders."""

from __future__ import annotations

import os
import sys
from pathlib import Path


def import_pyrender(backend: str):
    """Imports pyrender for ``backend``; the platform must be chosen before OpenGL loads."""
    current = os.environ.get("PYOPENGL_PLATFORM")

    if "OpenGL" in sys.modules and current not in (None, backend):
        raise RuntimeError(
            f"OpenGL was already loaded for platform '{current}'; cannot switch "
            f"to '{backend}' in this process"
        )
    os.environ["PYOPENGL_PLATFORM"] = backend
    try:
        import OpenGL.contextdata
        import pyrender
        import pyrender.renderer
        from OpenGL import GL
    except ImportError as err:  # pragma: no cover - depends on the machine
        raise ImportError(
            f"pyrender with the '{backend}' backend is not available ({err}); "
            "run `make setup` (Debian packages libegl1 libegl-mesa0 libgl1-mesa-dri "
            "libgbm1; libosmesa6 for osmesa)"
        ) from None
    # pyrender hard-codes 4x multisampling. On a CPU rasteriser it costs ~2x, and the resolve
    # blends segmentation colours at object edges into ids that do not exist: render single-sample.
    if not getattr(pyrender.renderer, "_ossid_single_sample", False):
        pyrender.renderer.glRenderbufferStorageMultisample = lambda target, _samples, fmt, w, h: (
            GL.glRenderbufferStorageMultisample(target, 0, fmt, w, h)
        )
        pyrender.renderer._ossid_single_sample = True
    # pyrender looks every uniform up by name on every draw (~400 lookups per frame, ~4 ms of
    # PyOpenGL overhead here): memoise per (GL context, program, name). Program ids are only
    # reused after a program is deleted, which happens in Renderer.close (it clears the memo).
    import pyrender.shader_program as shader_program

    if not getattr(shader_program, "_ossid_cached_locations", False):
        lookup = shader_program.glGetUniformLocation

        def cached_location(program_id, name):
            key = (OpenGL.contextdata.getContext(), int(program_id), name)
            loc = UNIFORM_LOCATIONS.get(key)
            if loc is None:
                loc = UNIFORM_LOCATIONS[key] = lookup(program_id, name)
            return loc

        shader_program.glGetUniformLocation = cached_location
        shader_program._ossid_cached_locations = True
    return pyrender


UNIFORM_LOCATIONS: dict = {}


SHADER_DIR = Path(__file__).with_name("shaders")


def use_our_shaders(offscreen_renderer, fast_fragment: bool) -> None:
    """Routes pyrender's mesh shaders to ours, on this renderer only.

    Always: our vertex shader (rotates normals by the model matrix instead of inverting a 4x4
    matrix per vertex: exact for rigid poses, ~1.4x faster RGB passes on llvmpipe). With
    ``fast_fragment``: our Lambert + Blinn-Phong fragment shader instead of pyrender's PBR one.
    """
    cache = offscreen_renderer._renderer._program_cache
    original = cache.get_program

    def get_program(vertex_shader, fragment_shader, geometry_shader=None, defines=None):
        if fragment_shader == "mesh.frag":  # os.path.join keeps an absolute path as is
            vertex_shader = str(SHADER_DIR / "mesh.vert")
            if fast_fragment:
                fragment_shader = str(SHADER_DIR / "mesh.frag")
        return original(vertex_shader, fragment_shader, geometry_shader, defines)

    cache.get_program = get_program
