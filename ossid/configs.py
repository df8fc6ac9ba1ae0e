"""The configs that ship with the package, found by name.

``scenes/`` (at the checkout's top level; installed as the package data ``ossid.scenes``, as
``weights/`` is installed as ``ossid.weights``) holds three kinds of YAML: the scene configs
themselves (what ``ossid generate`` draws: ``ycbv_novel``, ``lmo_like``, ``pretrain``, the
``shift_*`` scenes), ``scenes/recipes/`` (what ``ossid adapt`` runs: ``ossid``, the default,
``paper``, the paper's Algorithm 1, and ``object_guard``) and ``scenes/experiments/`` (what
``ossid experiment`` runs: ``demo``, ``heldout``, ``dev`` and a few studies). Everywhere a
command takes a config it takes a name of these or a path to a file of one's own; a file may
extend another with ``base: NAME`` (:func:`sim.configlib.load_yaml`), looked for beside the
file, then among the shipped configs of its kind.

The tiny version of every experiment, stream and run (seconds; what the test suite runs) is
defined once here: :data:`TINY_STREAMS`, :data:`TINY_SCENE` and :data:`TINY_ADAPT`.
"""

from __future__ import annotations

from pathlib import Path

from sim.configlib import ConfigError, load_config

PACKAGE_ROOT = Path(__file__).resolve().parent
#: the checkout's top level (where ``scenes/`` and ``weights/`` are), or the installed
#: package's folder, where ``pyproject.toml`` maps them (``ossid.scenes``, ``ossid.weights``)
DATA_ROOTS = (PACKAGE_ROOT.parent, PACKAGE_ROOT)
#: the shipped configs' folder: the checkout's ``scenes/``, else the installed package's copy
CONFIG_ROOT = next(
    (r / "scenes" for r in DATA_ROOTS if (r / "scenes" / "recipes").is_dir()),
    DATA_ROOTS[0] / "scenes",
)
KINDS = ("scenes", "recipes", "experiments")
#: the recipe every command runs by default
DEFAULT_RECIPE = "ossid"

#: streams in an experiment's tiny version
TINY_STREAMS = 2
#: scene overrides of the tiny version: 2 frames of 128 x 96, 3 objects and a distractor,
#: no sensor noise
TINY_SCENE = (
    "frames=2",
    "camera.width=128",
    "camera.height=96",
    "camera.fx=150",
    "camera.fy=150",
    "camera.cx=63.5",
    "camera.cy=47.5",
    "camera.radius_m=[0.6, 0.8]",
    "objects.count=[3, 3]",
    "distractors.count=[1, 1]",
    "sensor.depth.enabled=false",
    "sensor.rgb.enabled=false",
)
#: adapt overrides of the tiny version: 4 templates, a round every 2 labels of 4 samples
TINY_ADAPT = ("adapt.rounds.every=2", "adapt.rounds.samples=4", "adapt.n_templates=4")


def kind_folder(kind: str) -> Path:
    """The folder of the shipped configs of ``kind``: ``scenes/`` itself for the scene
    configs, ``scenes/recipes/`` and ``scenes/experiments/``."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, not {kind!r}")
    return CONFIG_ROOT if kind == "scenes" else CONFIG_ROOT / kind


def shipped(kind: str) -> list[str]:
    """The names of the shipped configs of ``kind`` (scenes, recipes or experiments)."""
    return sorted(p.stem for p in kind_folder(kind).glob("*.yaml"))


def search_path(kind: str) -> tuple[Path, ...]:
    """Where a ``base:`` named without a path is looked for after its own file's folder."""
    return (kind_folder(kind),)


def config_path(name_or_path: str | Path, kind: str, key: str = "") -> Path:
    """The file a config argument names: an existing file as given, else the shipped config
    of ``kind`` by that name (``ossid``, ``ossid.yaml`` or ``recipes/ossid.yaml``). ``key``:
    the setting that named it, for the error, which lists the shipped names."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    name = path.name[:-5] if path.name.endswith(".yaml") else path.name
    if path.parent in (Path("."), Path(kind)):
        found = kind_folder(kind) / f"{name}.yaml"
        if found.is_file():
            return found
    raise ConfigError(
        key,
        str(name_or_path),
        f"no such file, and no shipped {kind[:-1]} of that name "
        f"(shipped: {', '.join(shipped(kind))})",
    )


def load_named(cls, name_or_path: str | Path, kind: str, overrides: list[str] | None = None):
    """``cls`` (a config dataclass) from a shipped name or a file (:func:`config_path`), its
    ``base:`` chain resolved, with ``key=value`` overrides; errors name file, key and value."""
    return load_config(cls, config_path(name_or_path, kind), overrides, search=search_path(kind))


REPO_DIRS = ("weights", "scenes")


def shipped_file(path: str | Path) -> Path:
    """A relative path that names a file the package ships (``weights/detector_pretrain.pt``)
    resolved to it when the working directory has no such file; anything else unchanged."""
    path = Path(path)
    if path.is_absolute() or path.exists() or not path.parts or path.parts[0] not in REPO_DIRS:
        return path
    # the checkout's folder, then the installed package's copy (pyproject maps weights/ to
    # the package ossid.weights)
    for root in DATA_ROOTS:
        if (root / path).exists():
            return root / path
    return path


__all__ = [
    "CONFIG_ROOT",
    "DATA_ROOTS",
    "DEFAULT_RECIPE",
    "KINDS",
    "TINY_ADAPT",
    "TINY_SCENE",
    "TINY_STREAMS",
    "config_path",
    "kind_folder",
    "load_named",
    "search_path",
    "shipped",
    "shipped_file",
]
