"""BOP datasets: the reader (any BOP dataset) and the writer (ours)."""

from sim.bop.files import (
    BopFormatError,
    BopMissingFileError,
    find_image,
    finite_numbers,
    imread,
    int_keyed,
    load_json,
    positive_number,
)
from sim.bop.index import complete_scene_dirs, write_split_index, write_targets_from_gt
from sim.bop.model_reader import (
    LIBRARY_SOURCES,
    ObjectModel,
    library_name,
    listed_names,
    load_models,
    model_names,
)
from sim.bop.models import ModelRecord, model_diameter, write_models, write_ply
from sim.bop.reader import (
    AnnotatedInstance,
    BopGroundTruth,
    BopObservations,
    Observation,
    Target,
    open_bop,
)
from sim.bop.writer import (
    SCENE_DIR_RE,
    SCENE_FILES,
    SceneWriter,
    depth_to_png_units,
    dumps_json,
    mask_bbox,
    write_camera_json,
    write_json,
)

__all__ = [
    "AnnotatedInstance",
    "BopFormatError",
    "BopGroundTruth",
    "BopMissingFileError",
    "BopObservations",
    "LIBRARY_SOURCES",
    "ModelRecord",
    "ObjectModel",
    "Observation",
    "SCENE_DIR_RE",
    "SCENE_FILES",
    "SceneWriter",
    "Target",
    "complete_scene_dirs",
    "depth_to_png_units",
    "dumps_json",
    "mask_bbox",
    "model_diameter",
    "library_name",
    "model_names",
    "open_bop",
    "write_camera_json",
    "write_json",
    "write_models",
    "write_ply",
    "write_split_index",
    "write_targets_from_gt",
    "find_image",
    "finite_numbers",
    "imread",
    "int_keyed",
    "load_json",
    "positive_number",
    "listed_names",
    "load_models",
]
