"""The rasteriser's shifts (issue 39): light colour temperature, printed-sheet clutter on the
table and walls; each changes only what it names, and the datasets made before them keep
their identity."""

from __future__ import annotations

from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import pytest

from sim.config import GenerateConfig, identity_dict
from sim.configlib import ConfigError, load_config, to_dict
from sim.generate import blackbody_rgb
from sim.generate.sampling import build_scene, object_table
from sim.textures import add_clutter, table_texture

REPO = Path(__file__).resolve().parents[1]
SMALL = ["camera.width=64", "camera.height=48", "objects.count=[3, 3]", "scenes=1", "frames=2"]


@pytest.mark.parametrize(
    "kelvin, rgb",
    # published sRGB of black bodies (Mitchell Charity's table, 10-degree CMFs), /255
    [
        (2700, (255, 169, 87)),
        (4000, (255, 209, 163)),
        (6600, (255, 255, 255)),
        (10000, (202, 218, 255)),
    ],
)
def test_blackbody_colours_match_the_published_table(kelvin, rgb):
    want = np.array(rgb, float) / 255.0
    assert np.allclose(blackbody_rgb(kelvin), want / want.max(), atol=0.04)


def scene(*overrides):
    cfg = load_config(GenerateConfig, REPO / "scenes/ycbv_novel.yaml", [*SMALL, *overrides])
    return build_scene(cfg, 0, *object_table(cfg))[0]


def test_a_colour_temperature_tints_the_lights_and_changes_no_other_draw():
    plain = scene()
    warm = scene("lighting.temperature_k=[2000, 2500]")
    assert [o.name for o in warm.objects] == [o.name for o in plain.objects]
    assert all(
        np.array_equal(a.T_world_obj, b.T_world_obj) for a, b in zip(plain.objects, warm.objects)
    )
    assert np.array_equal(np.asarray(plain.T_world_cams), np.asarray(warm.T_world_cams))
    e0, e1 = plain.environment, warm.environment
    assert e0.table_texture == e1.table_texture and e0.ambient == e1.ambient
    for a, b in zip(e0.lights, e1.lights):
        assert a.position_m == b.position_m and a.intensity == b.intensity
        tint = np.asarray(b.color) / np.asarray(a.color)
        assert tint[0] == pytest.approx(1.0) and tint[2] < tint[1] < 1.0  # warmer: less blue
        # the tint is a black body's of 2000-2500 K
        lo, hi = blackbody_rgb(2000), blackbody_rgb(2500)
        assert lo[1] - 1e-9 <= tint[1] <= hi[1] + 1e-9


def test_clutter_covers_more_of_the_texture_the_stronger_it_is():
    base = table_texture("marble", 7, size=256)
    assert np.array_equal(table_texture("marble", 7, size=256, clutter=0.0), base)
    changed = [
        (table_texture("marble", 7, size=256, clutter=c) != base).any(-1).mean()
        for c in (0.25, 1.0)
    ]
    assert 0.02 < changed[0] < changed[1] < 0.9
    again = table_texture("marble", 7, size=256, clutter=1.0)
    assert np.array_equal(again, add_clutter(base, 7, 1.0))  # a pure function of (seed, clutter)
    env = scene("table.clutter=0.5", "background.clutter=1.0").environment
    assert (env.table_clutter, env.background_clutter) == (0.5, 1.0)
    with pytest.raises(ConfigError, match="clutter"):
        load_config(GenerateConfig, REPO / "scenes/ycbv_novel.yaml", ["table.clutter=2"])


def test_settings_added_later_leave_old_identities_as_they_were():
    cfg = load_config(GenerateConfig, REPO / "scenes/ycbv_novel.yaml", SMALL)
    d, full = identity_dict(cfg), to_dict(cfg)
    assert "temperature_k" not in d["lighting"] and "clutter" not in d["table"]
    assert "clutter" not in d["background"]
    full["lighting"].pop("temperature_k")
    full["table"].pop("clutter")
    full["background"].pop("clutter")
    assert d == full
    shifted = load_config(
        GenerateConfig,
        REPO / "scenes/ycbv_novel.yaml",
        [*SMALL, "lighting.temperature_k=[3000, 4000]", "table.clutter=0.5"],
    )
    d = identity_dict(shifted)
    assert d["lighting"]["temperature_k"] == [3000.0, 4000.0] or d["lighting"]["temperature_k"] == (
        3000.0,
        4000.0,
    )
    assert d["table"]["clutter"] == 0.5
    assert asdict(shifted.background)["clutter"] == 0.0


def test_every_shift_level_keeps_the_streams_layouts_and_camera_paths():
    from ossid.experiment import load_experiment

    small = load_config(GenerateConfig, REPO / "scenes/ycbv_novel.yaml", SMALL)
    shifted = ("lighting", "table", "background", "sensor", "appearance", "render")
    for name in ("shift_strength", "domain_shift", "domain_gap"):
        exp = load_experiment(name)
        scenes = []
        for cell in exp.cells:  # each cell's shifted sections on the small camera
            cfg = replace(small, **{k: getattr(cell.scene, k) for k in shifted})
            scenes.append(build_scene(cfg, 0, *object_table(cfg))[0])
        ref = scenes[0]
        for cell, s in zip(exp.cells, scenes):
            assert [o.name for o in s.objects] == [o.name for o in ref.objects], cell.levels
            for a, b in zip(s.objects, ref.objects):
                assert np.allclose(a.T_world_obj, b.T_world_obj, atol=1e-9), cell.levels
            assert np.array_equal(np.asarray(s.T_world_cams), np.asarray(ref.T_world_cams))
        assert len({repr(c.scene) for c in exp.cells}) == len(exp.cells)  # and they differ
