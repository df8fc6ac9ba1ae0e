"""The photoreal render backend (``render.backend: blenderproc``): Cycles through
BlenderProc, in worker processes, with the pyrender backend's ground truth. Needs the extra
``ossid-sim[photoreal]``; importing this package does not import Blender."""

from sim.photoreal.bproc_import import (
    EXTRA,
    PhotorealUnavailable,
    import_blenderproc,
    missing_extra_message,
    photoreal_available,
)
from sim.photoreal.payload import (
    environment_records,
    light_records,
    object_records,
    scene_payload,
    srgb_to_linear,
)
from sim.photoreal.renderer import DENOISERS, BlenderRenderer, BlenderSettings, BlenderWorkerError
from sim.photoreal.worker import BlenderScene, serve

__all__ = [
    "DENOISERS",
    "EXTRA",
    "BlenderRenderer",
    "BlenderScene",
    "BlenderSettings",
    "BlenderWorkerError",
    "PhotorealUnavailable",
    "environment_records",
    "import_blenderproc",
    "light_records",
    "missing_extra_message",
    "object_records",
    "photoreal_available",
    "scene_payload",
    "serve",
    "srgb_to_linear",
]
