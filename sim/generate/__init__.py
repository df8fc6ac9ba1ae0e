"""Dataset generation: scene sampling, dataset identity and resume, the local pool, the Ray
backend and the ``generate()`` entry."""

from sim.generate.driver import generate
from sim.generate.identity import (
    DATASET_FILE,
    FORMAT_VERSION,
    DatasetMismatchError,
    pid_alive,
    prepare_root,
    publish_scene,
    remove_stale_tmp,
    scene_dir,
)
from sim.generate.local import (
    SceneStats,
    close_renderers,
    generate_scene,
    generate_scenes_local,
    render_frames,
)
from sim.generate.ray import (
    RAY_EXTRA_HINT,
    RayOptions,
    RaySession,
    SceneTaskError,
    SceneTaskResult,
    generate_scenes_ray,
    import_ray,
    pack_folder,
    remove_scene_leftovers,
    run_scene_task,
    unpack_scene,
)
from sim.generate.sampling import blackbody_rgb, build_scene, object_table, scene_record

__all__ = [
    "DATASET_FILE",
    "DatasetMismatchError",
    "FORMAT_VERSION",
    "RAY_EXTRA_HINT",
    "RayOptions",
    "RaySession",
    "SceneStats",
    "SceneTaskError",
    "SceneTaskResult",
    "blackbody_rgb",
    "build_scene",
    "close_renderers",
    "generate",
    "generate_scene",
    "generate_scenes_local",
    "generate_scenes_ray",
    "import_ray",
    "object_table",
    "pack_folder",
    "pid_alive",
    "prepare_root",
    "publish_scene",
    "remove_scene_leftovers",
    "remove_stale_tmp",
    "render_frames",
    "run_scene_task",
    "scene_dir",
    "scene_record",
    "unpack_scene",
]
