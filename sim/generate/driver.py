"""``generate()``: a whole dataset (resumed), by the local pool or on Ray (same bytes)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from sim.bop import write_json, write_split_index
from sim.config import GenerateConfig
from sim.configlib import to_dict
from sim.generate.identity import prepare_root
from sim.generate.local import SceneStats, generate_scenes_local
from sim.generate.ray import generate_scenes_ray


def generate(
    cfg: GenerateConfig,
    root: str | Path,
    workers: int = 1,
    on_scene_done: Callable[[SceneStats], None] | None = None,
    ray_options=None,
) -> list[SceneStats]:
    """Generates ``cfg.scenes`` scenes into BOP dataset ``root`` (resuming), then the split index.

    ``workers`` local processes, or, given ``ray_options`` (:class:`sim.generate.ray.RayOptions`),
    one Ray task per scene; every backend writes the same bytes."""
    root = Path(root)
    prepare_root(cfg, root)
    write_json(root / "ossid_config_resolved.json", {"seed": cfg.seed, "config": to_dict(cfg)})
    ids = list(range(cfg.scenes))
    stats: list[SceneStats] = []
    if ray_options is not None:
        stats = generate_scenes_ray(cfg, root, ids, ray_options, on_scene_done)
    else:
        stats = generate_scenes_local(cfg, root, ids, workers, on_scene_done)
    write_split_index(root, cfg.output.split, cfg.output.min_visib_fract)
    return sorted(stats, key=lambda s: s.scene_id)
