"""Imports BlenderProc's Python API on the pip ``bpy`` module, in a plain Python process.

BlenderProc 2.8.0 expects to run inside a Blender binary it downloads (``blenderproc run``);
pip's ``bpy`` 4.2 has no binary. Its API works on pip ``bpy`` once its package is entered
as its own run-script mode would enter it, without the pip installs that mode does on start,
and with an ``init()`` that skips the UI-language switch (pip ``bpy`` has no translations).
Only the Blender worker process calls this (:mod:`sim.photoreal.worker`): BlenderProc sets
process-wide state (``PYOPENGL_PLATFORM``, ``OPENCV_IO_ENABLE_OPENEXR``) and the process
crashes at exit once it is loaded.
"""

from __future__ import annotations

import importlib
import logging
import os
import sys
from importlib.util import find_spec

EXTRA = "ossid-sim[photoreal]"
TESTED_VERSION = "2.8.0"
INSIDE = "INSIDE_OF_THE_INTERNAL_BLENDER_PYTHON_ENVIRONMENT"
log = logging.getLogger(__name__)
RUN_SCRIPT = "OUTSIDE_OF_THE_INTERNAL_BLENDER_PYTHON_ENVIRONMENT_BUT_IN_RUN_SCRIPT"


class PhotorealUnavailable(ImportError):
    """The photoreal extra (pip ``bpy`` and ``blenderproc``) is not installed."""


def missing_extra_message(err) -> str:
    """What to install, naming the extra (``err``: what was missing)."""
    return (
        f"render.backend=blenderproc needs the photoreal extra ({err}): "
        f"pip install '{EXTRA}' (Python 3.11; bpy 4.2 and blenderproc 2.8.0, ~900 MB)"
    )


def photoreal_available() -> bool:
    """Whether ``bpy`` and ``blenderproc`` can be found, without importing them."""
    return find_spec("bpy") is not None and find_spec("blenderproc") is not None


def import_blenderproc():
    """Returns the ``blenderproc`` module with its API loaded, BlenderProc initialised."""
    if "blenderproc" in sys.modules and hasattr(sys.modules["blenderproc"], "renderer"):
        return sys.modules["blenderproc"]
    try:
        import bpy  # noqa: F401  (first: a failure here names the real cause)

        os.environ[RUN_SCRIPT] = "1"  # the package's own check passes, its API is not loaded
        import blenderproc
    except ImportError as err:
        raise PhotorealUnavailable(missing_extra_message(err)) from None
    finally:
        os.environ.pop(RUN_SCRIPT, None)
    from blenderproc.python.utility.SetupUtility import SetupUtility

    SetupUtility.setup = staticmethod(lambda *args, **kwargs: [])  # no pip installs at start
    site = os.path.abspath(os.path.join(os.path.dirname(blenderproc.__file__), ".."))
    del sys.modules["blenderproc"]
    os.environ[INSIDE] = "1"
    saved_path, saved_pythonpath = list(sys.path), os.environ.get("PYTHONPATH")
    sys.path.append(site)  # it removes one entry of its parent folder (site-packages) first
    try:
        bproc = importlib.import_module("blenderproc")  # now loads its API
    finally:
        sys.path[:] = saved_path
        os.environ.pop(INSIDE, None)
        if saved_pythonpath is not None:  # it unsets PYTHONPATH too
            os.environ["PYTHONPATH"] = saved_pythonpath
    if getattr(bproc, "__version__", None) != TESTED_VERSION:
        log.warning(
            "blenderproc %s: this shim was written for %s (its private start-up calls may differ)",
            getattr(bproc, "__version__", "?"),
            TESTED_VERSION,
        )
    _init(bproc)
    return bproc


def _init(bproc) -> None:
    """``bproc.init()`` without the UI-language switch, which fails on pip ``bpy``."""
    import bpy
    from blenderproc.python.renderer import RendererUtility
    from blenderproc.python.utility import Initializer
    from blenderproc.python.utility.GlobalStorage import GlobalStorage

    if GlobalStorage.is_in_storage("bproc_init_complete"):
        return
    Initializer.clean_up(clean_up_camera=True)
    bpy.context.scene.render.engine = "CYCLES"
    RendererUtility.set_render_devices(use_only_cpu=True)
    Initializer._Initializer.set_default_parameters()  # what init() does; no public twin
    GlobalStorage.add("bproc_init_complete", True)
