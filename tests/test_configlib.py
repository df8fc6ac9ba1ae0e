"""Config loading: types, unknown keys, overrides, file errors and validation name the key."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml

from sim.config import CameraConfig, GenerateConfig, ObjectsConfig
from sim.configlib import (
    ConfigError,
    from_dict,
    load_config,
    load_yaml,
    parse_overrides,
    set_dotted,
    to_dict,
)

REPO = Path(__file__).resolve().parents[1]
SCENE_FILES = [
    REPO / "scenes" / "pretrain.yaml",
    REPO / "scenes" / "ycbv_novel.yaml",
]


@dataclass(frozen=True)
class Inner:
    count: tuple[int, int] = (1, 2)
    scale: float = 1.0
    names: tuple[str, ...] = ("a",)
    label: str | None = None

    def validate(self) -> None:
        if self.count[0] < 0:
            raise ConfigError("count", list(self.count), "must be >= 0")


@dataclass(frozen=True)
class Deep:
    inner: Inner = field(default_factory=Inner)
    on: bool = False


@dataclass(frozen=True)
class Outer:
    n: int = 1
    flag: bool = False
    inner: Inner = field(default_factory=Inner)
    deep: Deep = field(default_factory=Deep)

    def validate(self) -> None:
        if self.n > 100:
            raise ConfigError("n", self.n, "must be <= 100")


def raises_config_error(fn, *args, **kwargs) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        fn(*args, **kwargs)
    return info.value


def write(tmp_path: Path, text: str, name: str = "cfg.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


# --- small test dataclasses -------------------------------------------------------------


def test_defaults_and_types():
    cfg = from_dict(Outer, {})
    assert cfg == Outer()
    cfg = from_dict(
        Outer,
        {
            "n": 7,
            "flag": True,
            "inner": {"count": [3, 4], "scale": 2, "names": ["x", "y"], "label": "L"},
            "deep": {"on": True, "inner": {"scale": 0.5}},
        },
    )
    assert cfg.n == 7 and cfg.flag is True
    assert cfg.inner == Inner(count=(3, 4), scale=2.0, names=("x", "y"), label="L")
    assert isinstance(cfg.inner.scale, float)
    assert isinstance(cfg.inner.count, tuple)
    assert cfg.deep == Deep(inner=Inner(scale=0.5), on=True)


def test_scalar_for_range_and_variable_tuple():
    cfg = from_dict(Outer, {"inner": {"count": 5, "names": "solo"}})
    assert cfg.inner.count == (5, 5)
    assert cfg.inner.names == ("solo",)


def test_exponent_without_a_dot_is_a_number():
    # YAML 1.1 (PyYAML) reads 1e-3 as the string "1e-3"; a float field takes it as 0.001
    assert yaml.safe_load("x: 1e-3")["x"] == "1e-3"
    cfg = from_dict(Outer, {"inner": {"scale": "1e-3"}})
    assert cfg.inner.scale == pytest.approx(0.001) and type(cfg.inner.scale) is float
    assert from_dict(Outer, {"inner": {"scale": "-2E+2"}}).inner.scale == -200.0
    for bad in ("1e", "e-3", "1e-3x", "0x10"):
        assert raises_config_error(from_dict, Outer, {"inner": {"scale": bad}}).value == bad


def test_integral_float_accepted_for_int_and_optional_none():
    cfg = from_dict(Outer, {"n": 3.0, "inner": {"label": None}})
    assert cfg.n == 3 and type(cfg.n) is int
    assert cfg.inner.label is None


@pytest.mark.parametrize(
    "data, key",
    [
        ({"cout": 3}, "cout"),
        ({"inner": {"cout": 3}}, "inner.cout"),
        ({"deep": {"inner": {"nmes": ["a"]}}}, "deep.inner.nmes"),
    ],
)
def test_unknown_key_rejected_with_dotted_key(data, key):
    err = raises_config_error(from_dict, Outer, data)
    assert err.key == key
    assert f"'{key}'" in str(err)
    assert "unknown key" in str(err)


@pytest.mark.parametrize(
    "data, key, value",
    [
        ({"n": "abc"}, "n", "abc"),
        ({"n": 2.5}, "n", 2.5),
        ({"n": True}, "n", True),
        ({"flag": "yes"}, "flag", "yes"),
        ({"flag": 1}, "flag", 1),
        ({"inner": {"scale": "big"}}, "inner.scale", "big"),
        ({"inner": {"scale": False}}, "inner.scale", False),
        ({"inner": {"count": [1, 2, 3]}}, "inner.count", [1, 2, 3]),
        ({"inner": {"count": ["x", 2]}}, "inner.count[0]", "x"),
        ({"inner": {"names": ["a", 3]}}, "inner.names[1]", 3),
        ({"inner": {"label": 5}}, "inner.label", 5),
        ({"inner": 3}, "inner", 3),
        ({"n": None}, "n", None),
        ({"deep": {"inner": {"count": "many"}}}, "deep.inner.count[0]", "many"),
    ],
)
def test_wrong_types_rejected_naming_key(data, key, value):
    err = raises_config_error(from_dict, Outer, data)
    assert err.key == key
    assert err.value == value
    assert f"key '{key}' = {value!r}" in str(err)


@pytest.mark.parametrize(
    "data, key, value",
    [
        ({"inner": {"count": [-1, 2]}}, "inner.count", [-1, 2]),
        ({"deep": {"inner": {"count": -3}}}, "deep.inner.count", [-3, -3]),
        ({"n": 101}, "n", 101),
    ],
)
def test_validate_errors_are_located(data, key, value):
    err = raises_config_error(from_dict, Outer, data)
    assert err.key == key and err.value == value
    assert f"key '{key}' = {value!r}" in str(err)


def test_config_error_located():
    err = ConfigError("count", 3, "bad")
    moved = err.located("objects", source="f.yaml")
    assert moved.key == "objects.count" and moved.source == "f.yaml"
    assert str(moved) == "f.yaml: key 'objects.count' = 3: bad"
    assert str(err) == "key 'count' = 3: bad"
    assert isinstance(err, ValueError)


def test_small_round_trip():
    cfg = Outer(n=4, inner=Inner(count=(0, 9), names=("p", "q"), label=None))
    d = to_dict(cfg)
    assert d["inner"]["count"] == [0, 9] and d["inner"]["names"] == ["p", "q"]
    assert from_dict(Outer, d) == cfg
    assert from_dict(Outer, yaml.safe_load(yaml.safe_dump(d))) == cfg


# --- overrides --------------------------------------------------------------------------


def test_parse_overrides_yaml_typed():
    out = parse_overrides(["a.b=3", "c=[1, 2]", "d=x=y", " e = 0.5", "f=true", "g=", "h=null"])
    assert out == [
        ("a.b", 3),
        ("c", [1, 2]),
        ("d", "x=y"),
        ("e", 0.5),
        ("f", True),
        ("g", None),
        ("h", None),
    ]


@pytest.mark.parametrize("item", ["a", "=3", " =3", "a=[1, 2"])
def test_parse_overrides_rejects(item):
    raises_config_error(parse_overrides, [item])


def test_parse_overrides_missing_equals_names_item():
    err = raises_config_error(parse_overrides, ["camera.radius_m"])
    assert "camera.radius_m" in str(err)
    assert "key=value" in str(err)


def test_set_dotted():
    data = {"a": {"b": 1}, "s": 2}
    set_dotted(data, "a.c", 3)
    set_dotted(data, "x.y.z", 4)
    assert data == {"a": {"b": 1, "c": 3}, "s": 2, "x": {"y": {"z": 4}}}
    err = raises_config_error(set_dotted, data, "s.t", 5)
    assert err.key == "s.t"


def test_load_config_overrides_small(tmp_path):
    path = write(tmp_path, "n: 2\ninner:\n  scale: 3.0\n")
    cfg = load_config(Outer, path, ["inner.count=[4, 6]", "deep.on=true", "n=5"])
    assert cfg == Outer(n=5, inner=Inner(count=(4, 6), scale=3.0), deep=Deep(on=True))
    cfg = load_config(Outer, None, ["n=9"], base={"flag": True})
    assert cfg == Outer(n=9, flag=True)


# --- files ------------------------------------------------------------------------------


def test_unknown_key_in_file_names_file_and_key(tmp_path):
    path = write(tmp_path, "scenes: 2\nobjects:\n  cout: 3\n")
    err = raises_config_error(load_config, GenerateConfig, path)
    assert err.key == "objects.cout"
    assert err.source == str(path)
    assert str(path) in str(err) and "'objects.cout'" in str(err)


def test_validation_error_in_file_names_file_key_value(tmp_path):
    path = write(tmp_path, "frames: 0\n")
    err = raises_config_error(load_config, GenerateConfig, path)
    assert err.key == "frames" and err.value == 0
    assert str(err).startswith(f"{path}: key 'frames' = 0")


def test_type_error_in_file_names_file(tmp_path):
    path = write(tmp_path, "camera:\n  radius_m: [0.5, 0.6, 0.7]\n")
    err = raises_config_error(load_config, GenerateConfig, path)
    assert err.key == "camera.radius_m" and err.source == str(path)
    assert str(path) in str(err)


def test_bad_override_on_file(tmp_path):
    path = write(tmp_path, "scenes: 2\n")
    err = raises_config_error(load_config, GenerateConfig, path, ["objects.count=abc"])
    assert err.key == "objects.count[0]" and err.value == "abc"
    err = raises_config_error(load_config, GenerateConfig, path, ["scenes.x=1"])
    assert err.key == "scenes.x"


def test_malformed_yaml(tmp_path):
    path = write(tmp_path, "scenes: [1, 2\nframes: 3\n")
    err = raises_config_error(load_config, GenerateConfig, path)
    assert str(path) in str(err) and "malformed YAML" in str(err)
    err = raises_config_error(load_yaml, path)
    assert err.source == str(path)


def test_top_level_must_be_mapping(tmp_path):
    path = write(tmp_path, "- 1\n- 2\n")
    err = raises_config_error(load_config, GenerateConfig, path)
    assert str(path) in str(err) and "mapping" in str(err)


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    err = raises_config_error(load_config, GenerateConfig, path)
    assert str(path) in str(err)
    assert "cannot read" in str(err)


def test_empty_file_gives_defaults(tmp_path):
    path = write(tmp_path, "# nothing here\n")
    assert load_config(GenerateConfig, path) == GenerateConfig()


# --- the real GenerateConfig ------------------------------------------------------------


def test_load_config_real_overrides():
    path = SCENE_FILES[0]
    cfg = load_config(GenerateConfig, path, ["camera.radius_m=[0.5, 0.8]", "scenes=3"])
    assert cfg.camera.radius_m == (0.5, 0.8)
    assert all(type(v) is float for v in cfg.camera.radius_m)
    assert cfg.scenes == 3
    # the rest comes from the file
    plain = load_config(GenerateConfig, path)
    assert plain.scenes == 200 and plain.seed == 1000 and plain.camera.radius_m == (0.5, 1.0)
    assert cfg == dataclasses.replace(
        plain, scenes=3, camera=dataclasses.replace(plain.camera, radius_m=(0.5, 0.8))
    )


def test_real_file_values():
    cfg = load_config(GenerateConfig, SCENE_FILES[1])
    assert cfg.name == "ycbv_novel" and cfg.frames == 50
    assert cfg.objects == ObjectsConfig(split="ycbv", count=(5, 8), face_budget=3000)
    assert cfg.camera.elevation_deg == (30.0, 70.0)
    assert cfg.table.textures == ("marble", "noise", "plain")
    assert cfg.sensor.depth.enabled is True
    pre = load_config(GenerateConfig, SCENE_FILES[0])
    assert pre.distractors.count == (0, 0) and pre.distractors.split is None


@pytest.mark.parametrize(
    "data, key",
    [
        ({"objects": {"cout": 3}}, "objects.cout"),
        ({"sensor": {"depth": {"nope": 1}}}, "sensor.depth.nope"),
    ],
)
def test_real_unknown_key(data, key):
    err = raises_config_error(from_dict, GenerateConfig, data)
    assert err.key == key and f"'{key}'" in str(err)


@pytest.mark.parametrize(
    "data, key",
    [
        ({"scenes": "abc"}, "scenes"),
        ({"camera": {"radius_m": [0.5, 0.6, 0.7]}}, "camera.radius_m"),
        ({"camera": {"width": "wide"}}, "camera.width"),
        ({"table": {"size_m": [1.0]}}, "table.size_m"),
    ],
)
def test_real_wrong_types(data, key):
    err = raises_config_error(from_dict, GenerateConfig, data)
    assert err.key == key and f"'{key}'" in str(err)


def test_real_scalar_range():
    cfg = from_dict(GenerateConfig, {"objects": {"count": 5}, "camera": {"radius_m": 0.7}})
    assert cfg.objects.count == (5, 5)
    assert cfg.camera.radius_m == (0.7, 0.7)
    assert from_dict(GenerateConfig, {"table": {"textures": "wood"}}).table.textures == ("wood",)


@pytest.mark.parametrize(
    "data, key, value",
    [
        ({"objects": {"count": [-1, 3]}}, "objects.count", [-1, 3]),
        ({"objects": {"count": -2}}, "objects.count", [-2, -2]),
        ({"objects": {"count": [6, 3]}}, "objects.count", [6, 3]),
        ({"frames": 0}, "frames", 0),
        ({"scenes": 0}, "scenes", 0),
        ({"camera": {"elevation_deg": [-10, 5]}}, "camera.elevation_deg", [-10.0, 5.0]),
        ({"camera": {"elevation_deg": [10, 95]}}, "camera.elevation_deg", [10.0, 95.0]),
        ({"camera": {"radius_m": [0.5, 7.0]}}, "camera.radius_m", [0.5, 7.0]),
        ({"camera": {"zfar_m": 0.8}}, "camera.radius_m", [0.55, 0.9]),
        ({"camera": {"radius_m": [0.01, 0.5]}}, "camera.radius_m", [0.01, 0.5]),
        ({"table": {"textures": ["wood", "lava"]}}, "table.textures", "lava"),
        ({"camera": {"preset": "kinect"}}, "camera.preset", "kinect"),
        ({"camera": {"mode": "orbit"}}, "camera.mode", "orbit"),
        ({"distractors": {"count": [0, 2]}}, "distractors.split", None),
        ({"physics": {"time_step_s": 0}}, "physics.time_step_s", 0.0),
        ({"appearance": {"hue_jitter": 1.5}}, "appearance.hue_jitter", 1.5),
        ({"output": {"split": "a/b"}}, "output.split", "a/b"),
    ],
)
def test_real_validation_errors_name_key_and_value(data, key, value):
    err = raises_config_error(from_dict, GenerateConfig, data)
    assert err.key == key
    assert err.value == value
    assert f"key '{key}' = {value!r}" in str(err)


def test_real_validation_error_via_override():
    err = raises_config_error(
        load_config, GenerateConfig, SCENE_FILES[0], ["camera.elevation_deg=[-10, 5]"]
    )
    assert err.key == "camera.elevation_deg" and err.value == [-10.0, 5.0]
    assert str(SCENE_FILES[0]) in str(err)


def test_camera_intrinsics_values():
    w, h, fx, fy, cx, cy = CameraConfig(preset="lmo", width=320, height=240).intrinsics_values()
    assert (w, h) == (320, 240)
    # resizing the preset image keeps its field of view: everything scales
    assert fx == pytest.approx(572.4114 / 2) and fy == pytest.approx(573.57043 / 2)
    assert cx == pytest.approx(325.2611 / 2) and cy == pytest.approx(242.04899 / 2)
    # explicit values win
    w, h, fx, *_ = CameraConfig(preset="lmo", width=320, height=240, fx=500.0).intrinsics_values()
    assert fx == 500.0


@pytest.mark.parametrize("path", SCENE_FILES, ids=lambda p: p.name)
def test_to_dict_from_dict_round_trip(path):
    cfg = load_config(GenerateConfig, path)
    d = to_dict(cfg)
    assert isinstance(d, dict) and isinstance(d["camera"]["radius_m"], list)
    assert from_dict(GenerateConfig, d) == cfg
    # and through YAML text (to_dict gives plain data)
    assert from_dict(GenerateConfig, yaml.safe_load(yaml.safe_dump(d))) == cfg
    # to_dict covers every field
    assert set(d) == {f.name for f in dataclasses.fields(GenerateConfig)}


def test_default_round_trip():
    cfg = GenerateConfig()
    assert from_dict(GenerateConfig, to_dict(cfg)) == cfg


@pytest.mark.parametrize(
    "override, key",
    [
        ("camera.radius_m=.nan", "camera.radius_m[0]"),
        ("physics.max_time_s=.inf", "physics.max_time_s"),
        ("camera.znear_m=0", "camera.znear_m"),
        ("background.textures=[]", "background.textures"),
        ("lighting.count=[6, 8]", "lighting.count"),
        ("output.depth_scale=0.05", "output.depth_scale"),
        ("camera.cx=-5000", "camera.cx"),
        ("objects.count=[1, 500]", "objects.count"),
    ],
)
def test_values_that_would_fail_later_are_rejected_up_front(override, key):
    err = raises_config_error(load_config, GenerateConfig, SCENE_FILES[0], [override])
    assert err.key == key, str(err)


def test_config_error_survives_pickling():
    import pickle

    err = ConfigError("a.b", 3, "bad", "f.yaml")
    back = pickle.loads(pickle.dumps(err))
    assert (back.key, back.value, back.reason, back.source) == ("a.b", 3, "bad", "f.yaml")
    assert str(back) == str(err)


# ---- base: a config extends another -------------------------------------------------------


def test_base_deep_merges_sections_and_replaces_values(tmp_path):
    (tmp_path / "parent.yaml").write_text(
        "name: parent\nsection: {a: 1, b: {c: 2, d: 3}}\nitems: [1, 2, 3]\nkeep: x\n"
    )
    (tmp_path / "child.yaml").write_text(
        "base: parent\nname: child\nsection: {b: {d: 4}, e: 5}\nitems: [9]\nkeep: null\n"
    )
    assert load_yaml(tmp_path / "child.yaml") == {
        "name": "child",
        "section": {"a": 1, "b": {"c": 2, "d": 4}, "e": 5},
        "items": [9],  # a list replaces, it is not merged
        "keep": None,  # an explicit null overrides
    }


def test_base_chains_and_searches_folders_after_the_files_own(tmp_path):
    shipped = tmp_path / "shipped"
    shipped.mkdir()
    (shipped / "root.yaml").write_text("x: 1\ny: 1\nz: 1\n")
    (shipped / "mid.yaml").write_text("base: root\ny: 2\n")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "leaf.yaml").write_text("base: mid\nz: 3\n")
    with pytest.raises(ConfigError, match="base.*mid.*no such config"):
        load_yaml(mine / "leaf.yaml")
    assert load_yaml(mine / "leaf.yaml", search=(shipped,)) == {"x": 1, "y": 2, "z": 3}
    # a file of the same name beside the including file wins over the search folders
    (mine / "mid.yaml").write_text("y: 7\n")
    assert load_yaml(mine / "leaf.yaml", search=(shipped,)) == {"y": 7, "z": 3}


def test_base_cycle_is_refused_naming_the_files(tmp_path):
    (tmp_path / "a.yaml").write_text("base: b.yaml\nv: 1\n")
    (tmp_path / "b.yaml").write_text("base: a\nv: 2\n")
    with pytest.raises(ConfigError, match=r"cycle: .*a\.yaml -> .*b\.yaml -> .*a\.yaml"):
        load_yaml(tmp_path / "a.yaml")
    # a file is never its own base: with no other config of that name there is none
    (tmp_path / "self.yaml").write_text("base: self\n")
    with pytest.raises(ConfigError, match="key 'base' = 'self': no such config"):
        load_yaml(tmp_path / "self.yaml")


def test_base_bad_value_names_the_file(tmp_path):
    (tmp_path / "bad.yaml").write_text("base: [a, b]\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml.*key 'base'"):
        load_config(GenerateConfig, tmp_path / "bad.yaml")


def test_load_config_follows_base_then_applies_overrides(tmp_path):
    (tmp_path / "parent.yaml").write_text("frames: 4\nscenes: 2\n")
    (tmp_path / "child.yaml").write_text("base: parent\nframes: 6\n")
    cfg = load_config(GenerateConfig, tmp_path / "child.yaml", ["scenes=3"])
    assert (cfg.frames, cfg.scenes) == (6, 3)
