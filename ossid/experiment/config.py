"""Controlled adaptation experiments: the experiment file and its cells.

An experiment file (``ossid experiment EXPERIMENT``: a shipped name, ``scenes/
experiments/``, or a path) names a base scene config (``ossid generate``'s), a base adapt
config (a recipe, ``ossid adapt``'s), the variants, one or two factors and the number of
independent streams per cell::

    name: label_noise
    scene: ycbv_novel                            # a shipped scene, or a path
    scene_overrides: [scenes=1, frames=30]       # key=value, as on the command line
    adapt: ossid                                 # a shipped recipe (the default), or a path
    adapt_overrides: [adapt.oracle.pose=false]
    variants: [baseline, oracle]
    factors:
      - key: adapt.adapt.oracle.label_noise      # adapt.<a key of the adapt config>
        levels: [0.0, 0.1, 0.2, 0.4]
    streams: 3                                   # stream k has seed `seed + k`
    seed: 9100

A factor's ``key`` is ``scene.<dotted key>`` (of the scene config) or ``adapt.<dotted key>``
(of the adapt config, whose own ``adapt:`` block makes ``adapt.adapt.rounds.lr``); or ``scene`` or
``adapt`` alone, whose levels are configs (names or paths: two regimes as named scene
configs, two recipes; the experiment's overrides apply to each). The cells are the
product of the factors' levels. Stream k of every cell has the same seed, so cells that
differ in an adapt setting run on the very same frames (their datasets are shared) and cells
that differ in a scene setting see the same scene layouts drawn under another setting.
Paths in the file (``scene``, ``adapt``, the adapt config's weights) are relative to the
working directory, as everywhere in the project; a name is looked up among the shipped
configs (:func:`ossid.configs.config_path`). Without a ``tiny:`` block an experiment's tiny
version is the shared one (:mod:`ossid.configs`).

:func:`load_experiment` validates everything before anything runs: the file's own keys, and
every cell's scene and adapt config (an unknown key or a level the config rejects raises one
:class:`~sim.configlib.ConfigError` naming the experiment file, the factor and the level).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from ossid.common import settings_key
from ossid.configs import TINY_ADAPT, TINY_SCENE, TINY_STREAMS, config_path, search_path
from ossid.online import VARIANTS
from ossid.run.config import RunConfig
from sim.config import GenerateConfig, identity_dict
from sim.configlib import (
    ConfigError,
    from_dict,
    load_config,
    load_yaml,
    parse_overrides,
    set_dotted,
)

TARGETS = ("scene", "adapt")


@dataclass(frozen=True)
class Factor:
    """One controlled factor: ``key`` (``scene.<dotted>`` or ``adapt.<dotted>``), its
    ``levels`` (any YAML values the key accepts) and an axis ``label`` for the figures."""

    key: str
    levels: tuple[Any | None, ...]  # None: the setting unset (e.g. a check off)
    label: str | None = None

    def __post_init__(self) -> None:
        target = self.key.partition(".")[0]
        if target not in TARGETS:
            raise ConfigError(
                "key", self.key, "must be scene or adapt (the file), or scene.KEY or adapt.KEY"
            )
        if not self.levels:
            raise ConfigError("levels", self.levels, "needs at least one level")
        if len({repr(v) for v in self.levels}) != len(self.levels):
            raise ConfigError("levels", list(self.levels), "repeats a level")

    @property
    def target(self) -> str:
        return self.key.partition(".")[0]

    @property
    def dotted(self) -> str:
        return self.key.partition(".")[2]

    @property
    def whole_file(self) -> bool:
        """The factor's levels are config files (key ``scene`` or ``adapt``)."""
        return self.key in TARGETS

    @property
    def axis(self) -> str:
        return self.label or self.dotted or f"{self.key} config"


@dataclass(frozen=True)
class TinyConfig:
    """What makes an experiment's tiny version: fewer streams, overrides applied after the
    experiment's own (smaller frames, fewer of them), and other levels per factor."""

    streams: int = TINY_STREAMS
    scene_overrides: tuple[str, ...] = TINY_SCENE
    adapt_overrides: tuple[str, ...] = TINY_ADAPT
    levels: tuple[tuple[Any, ...], ...] = ()  # per factor, in order; empty: the same


@dataclass(frozen=True)
class ExperimentConfig:
    """What an experiment file holds (see the module docstring)."""

    name: str = "experiment"
    scene: str = "ycbv_novel"
    scene_overrides: tuple[str, ...] = ()
    adapt: str = "ossid"
    adapt_overrides: tuple[str, ...] = ()
    variants: tuple[str, ...] = ("baseline", "ossid", "oracle")
    factors: tuple[Factor, ...] = ()
    streams: int = 3
    seed: int = 0
    # torch threads of each task (the same in both backends, so local and Ray runs give the
    # same numbers; a task is mostly single-threaded Python)
    threads_per_task: int = 1
    # the differences reported per cell, paired over streams ("a-b": variant a minus b)
    differences: tuple[str, ...] = ("ossid-baseline", "oracle-baseline")
    # time ratios per cell, over streams ("a/b": variant a's ms per frame over b's; e.g.
    # zephyr/baseline, the speedup of posing in the detector's crop)
    ratios: tuple[str, ...] = ()
    description: str = ""
    # the tiny version (``ossid experiment --tiny``: seconds to a minute, what the test
    # suite runs end to end); a file's ``tiny:`` block changes the shared one's keys it names
    tiny: TinyConfig = field(default_factory=TinyConfig)

    def __post_init__(self) -> None:
        for r in self.ratios:
            a, _, b = r.partition("/")
            if not b or a not in self.variants or b not in self.variants:
                raise ConfigError("ratios", r, "must be 'a/b' with a and b among the variants")
        if not 1 <= len(self.factors) <= 2:
            raise ConfigError("factors", len(self.factors), "an experiment has one or two factors")
        if len({f.key for f in self.factors}) != len(self.factors):
            raise ConfigError("factors", [f.key for f in self.factors], "a key appears twice")
        if self.streams < 1:
            raise ConfigError("streams", self.streams, "must be >= 1")
        if self.seed < 0:
            raise ConfigError("seed", self.seed, "must be >= 0 (stream k's seed is seed + k)")
        if self.threads_per_task < 1:
            raise ConfigError("threads_per_task", self.threads_per_task, "must be >= 1")
        if not self.variants:
            raise ConfigError("variants", list(self.variants), "names no variant")
        for d in self.differences:
            a, _, b = d.partition("-")
            if not b or a not in self.variants or b not in self.variants:
                raise ConfigError("differences", d, "must be 'a-b' with a and b among the variants")


@dataclass(frozen=True)
class Cell:
    """One combination of factor levels: ``levels`` maps each factor key to its level;
    ``scene`` is the resolved scene config (its seed that of stream 0) and ``run`` the
    resolved adapt config (its ``data`` set per stream)."""

    index: int
    levels: dict
    scene: GenerateConfig
    run: RunConfig

    @property
    def id(self) -> str:
        return f"cell{self.index:03d}"

    def scene_for(self, seed: int) -> GenerateConfig:
        return replace(self.scene, seed=seed)


@dataclass(frozen=True)
class Experiment:
    """A validated experiment: its config, source file and cells."""

    cfg: ExperimentConfig
    source: str
    cells: list[Cell] = field(default_factory=list)

    def seeds(self) -> list[int]:
        return [self.cfg.seed + k for k in range(self.cfg.streams)]


def data_id(scene: GenerateConfig) -> str:
    """A stream dataset's folder name: a hash of its resolved scene config (seed included),
    so cells with the same scene settings share it."""
    return f"{scene.name}-{settings_key(identity_dict(scene))}"


KIND = {"scene": "scenes", "adapt": "recipes"}


def _resolve(cls, path: str, overrides: tuple[str, ...], sets: list[tuple[str, Any]], what: str):
    """``cls`` from ``path`` (a file or a shipped name) with the experiment's overrides, then
    the cell's factor levels."""
    found = config_path(path, KIND[what], what)
    data = load_yaml(found, search_path(KIND[what]))
    try:
        for key, value in parse_overrides(list(overrides)):
            set_dotted(data, key, value)
    except ConfigError as err:
        raise err.located(f"{what}_overrides") from None
    for key, value in sets:
        set_dotted(data, key, value)
    try:
        return from_dict(cls, data)
    except ConfigError as err:
        raise err.located(what) from None


def tiny_version(cfg: ExperimentConfig) -> ExperimentConfig:
    """The experiment with its ``tiny`` settings applied."""
    t = cfg.tiny
    if t.levels and len(t.levels) != len(cfg.factors):
        raise ConfigError("tiny.levels", list(t.levels), "needs one list of levels per factor")
    factors = tuple(
        replace(f, levels=tuple(t.levels[i])) if t.levels else f for i, f in enumerate(cfg.factors)
    )
    return replace(
        cfg,
        streams=t.streams,
        scene_overrides=cfg.scene_overrides + t.scene_overrides,
        adapt_overrides=cfg.adapt_overrides + t.adapt_overrides,
        factors=factors,
    )


def load_experiment(
    path: str | Path, overrides: list[str] | None = None, tiny: bool = False
) -> Experiment:
    """Reads and validates an experiment file (``key=value`` overrides of its own keys, e.g.
    ``streams=1``; with ``tiny``, its ``tiny`` overrides first), resolving every cell; errors
    name the file, the key and the value."""
    source = str(path)
    try:
        path = config_path(path, "experiments")
        source = str(path)
        cfg = load_config(ExperimentConfig, path, overrides, search=search_path("experiments"))
        if tiny:
            cfg = tiny_version(cfg)
    except ConfigError as err:
        raise err.located(source=source) from None
    bad = [v for v in cfg.variants if v not in VARIANTS]
    if bad:
        raise ConfigError("variants", bad, f"not in {', '.join(VARIANTS)}", source)
    cells = []
    for index, combo in enumerate(itertools.product(*(f.levels for f in cfg.factors))):
        levels = {f.key: v for f, v in zip(cfg.factors, combo)}
        where = ", ".join(f"{k}={v!r}" for k, v in levels.items())
        paths = {"scene": cfg.scene, "adapt": cfg.adapt}
        for f, v in zip(cfg.factors, combo):
            if f.whole_file:
                paths[f.key] = str(v)
        try:
            scene = _resolve(
                GenerateConfig,
                paths["scene"],
                cfg.scene_overrides,
                [
                    (f.dotted, v)
                    for f, v in zip(cfg.factors, combo)
                    if f.target == "scene" and f.dotted
                ],
                "scene",
            )
            run = _resolve(
                RunConfig,
                paths["adapt"],
                cfg.adapt_overrides,
                [
                    (f.dotted, v)
                    for f, v in zip(cfg.factors, combo)
                    if f.target == "adapt" and f.dotted
                ],
                "adapt",
            )
        except ConfigError as err:
            raise ConfigError(
                err.key, err.value, f"{err.reason} (in the cell {where})", source
            ) from None
        run = replace(run, variants=cfg.variants)
        cells.append(Cell(index, levels, replace(scene, seed=cfg.seed), run))
    return Experiment(cfg, source, cells)
