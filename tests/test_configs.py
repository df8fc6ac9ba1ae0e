"""The shipped configs: found by name, docs/config.md generated from the dataclasses, the
package list complete, and the held-out seed registry (docs/heldout.yaml) consistent with the
shipped experiments and the commands the docs give."""

from __future__ import annotations

import itertools
import re
from pathlib import Path

import pytest
import tomllib
import yaml

from ossid.cli.reference import config_reference, field_comments, unit_of
from ossid.configs import (
    CONFIG_ROOT,
    KINDS,
    config_path,
    load_named,
    shipped,
    shipped_file,
)
from ossid.experiment import load_experiment
from ossid.online import CarryConfig, CropConfig
from ossid.run import RunConfig
from sim.configlib import ConfigError

REPO = Path(__file__).resolve().parents[1]
REGISTRY = REPO / "docs" / "heldout.yaml"


def test_configs_are_found_by_name_by_file_name_or_by_path(tmp_path, monkeypatch):
    found = CONFIG_ROOT / "recipes" / "ossid.yaml"
    for name in ("ossid", "ossid.yaml", "recipes/ossid.yaml", str(found)):
        assert config_path(name, "recipes") == found
    # the scene configs are scenes/ itself, at the checkout's top level (recipes and
    # experiments in folders of it)
    assert CONFIG_ROOT == REPO / "scenes"
    for name in ("ycbv_novel", "ycbv_novel.yaml"):
        assert config_path(name, "scenes") == CONFIG_ROOT / "ycbv_novel.yaml"
    mine = tmp_path / "ossid.yaml"  # a file of one's own wins over the shipped name
    mine.write_text("base: ossid\nname: mine\n")
    monkeypatch.chdir(tmp_path)
    assert config_path("ossid.yaml", "recipes") == Path("ossid.yaml")
    assert load_named(RunConfig, "ossid.yaml", "recipes").name == "mine"
    with pytest.raises(ConfigError, match=r"'adapt' = 'osid'.*shipped: .*object_guard, ossid"):
        config_path("osid", "recipes", "adapt")
    with pytest.raises(ConfigError, match="no shipped scene"):
        config_path("elsewhere/ycbv_novel.yaml", "scenes")


def test_every_kind_ships_configs_and_the_recipes_extend_ossid():
    assert {k: bool(shipped(k)) for k in KINDS} == dict.fromkeys(KINDS, True)
    assert {"ossid", "paper"} <= set(shipped("recipes"))
    assert {"demo", "heldout", "dev"} <= set(shipped("experiments"))
    for name in shipped("recipes"):
        if name != "ossid":
            text = (CONFIG_ROOT / "recipes" / f"{name}.yaml").read_text()
            assert re.search(r"^base: ossid$", text, re.M), name


def test_a_users_recipe_extends_a_shipped_one_by_name(tmp_path):
    mine = tmp_path / "mine.yaml"
    mine.write_text("base: paper\nadapt: {rounds: {lr: 0.002}}\n")
    cfg = load_named(RunConfig, mine, "recipes")
    paper = load_named(RunConfig, "paper", "recipes")
    assert cfg.adapt.rounds.lr == 0.002 and cfg.adapt.crop.score == paper.adapt.crop.score == 0.5
    assert cfg.adapt.rounds.every == paper.adapt.rounds.every  # the rest of the section kept
    assert cfg.name == "paper" and cfg.adapt.carry.frames == 0


@pytest.mark.parametrize(
    "override, message",
    [
        (
            "adapt.crop_score=0.3",
            "key 'adapt.crop_score' = 0.3: this key moved: it is now 'adapt.crop.score'",
        ),
        ("adapt.propagate_bars=true", "it is now 'adapt.carry.filters'"),
        (
            "adapt.gate_labels=4",
            "key 'adapt.gate_labels' = 4: this setting was removed (an ablation",
        ),
        (
            "adapt.rounds.evry=4",
            "key 'adapt.rounds.evry' = 4: unknown key (known: backend, background, batch",
        ),
    ],
)
def test_an_old_flat_key_is_refused_naming_its_new_place(override, message):
    with pytest.raises(ConfigError) as err:
        load_named(RunConfig, "ossid", "recipes", [override])
    assert message in str(err.value) and "ossid.yaml" in str(err.value)


def test_shipped_weights_resolve_outside_the_checkout(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = shipped_file("weights/detector_pretrain.pt")
    assert path.is_absolute() and path.is_file()
    assert Path(RunConfig().detector) == path
    assert shipped_file("weights/none.pt") == Path("weights/none.pt")  # left for the error
    assert shipped_file("data/x") == Path("data/x")


def test_docs_config_md_is_generated_from_the_dataclasses():
    """Run `python -m ossid.cli.reference > docs/config.md` when this fails."""
    assert (REPO / "docs" / "config.md").read_text() == config_reference()


def test_the_reference_reads_comments_units_and_defaults():
    assert field_comments(CropConfig)["score"].startswith("boxes at or above join the region")
    assert "ICP" in field_comments(CarryConfig)["icp_m"]
    assert (unit_of("support_margin_m"), unit_of("visib_delta_mm"), unit_of("lr")) == (
        "m",
        "mm",
        "",
    )
    text = config_reference()
    row = next(line for line in text.splitlines() if line.startswith("| `icp_m`"))
    assert "`0.01`" in row and "| m |" in row and "must be in (0, 0.1] m" in row
    row = next(line for line in text.splitlines() if line.startswith("| `quantity`"))
    assert "one of confidence, score, joint" in row and "`joint`" in row
    assert "### `adapt.carry` (CarryConfig)" in text and "### `adapt.rounds` (RoundsConfig)" in text


def test_the_package_list_holds_every_package():
    """pyproject.toml lists the packages (it maps the top-level data folders scenes/ and
    weights/ into two); a new one must be added."""
    listed = set(
        tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]
    )
    on_disk = {
        ".".join(p.parent.relative_to(REPO).parts)
        for pkg in ("sim", "ossid")
        for p in (REPO / pkg).rglob("__init__.py")
    }
    assert listed == on_disk | {"ossid.scenes", "ossid.weights"}
    mapped = tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert mapped["package-dir"] == {"ossid.scenes": "scenes", "ossid.weights": "weights"}
    assert set(mapped["package-data"]["ossid.scenes"]) == {
        "*.yaml",
        "recipes/*.yaml",
        "experiments/*.yaml",
    }


# ---- the held-out registry --------------------------------------------------------------


def registry() -> dict:
    return yaml.safe_load(REGISTRY.read_text())


def test_the_registry_is_well_formed():
    reg = registry()
    sets = reg["sets"]
    names = [s["name"] for s in sets]
    assert len(names) == len(set(names))
    shipped_names = {reg["shipped_recipe"], *reg.get("shipped_recipe_aliases", [])}
    for s in sets:
        assert s["role"] in ("heldout", "dev", "demo", "bench"), s["name"]
        assert s["seeds"] and all(isinstance(x, int) and x >= 0 for x in s["seeds"]), s["name"]
        assert isinstance(s["fresh_for_shipped"], bool) and isinstance(s["recipes"], list)
        if s["fresh_for_shipped"]:  # fresh: nothing judged on it, least of all the shipped one
            assert s["role"] != "dev" and not s["recipes"], s["name"]
        if shipped_names & set(s["recipes"]):
            assert not s["fresh_for_shipped"], s["name"]
        for folder in s.get("results", []):
            assert (REPO / folder).is_dir(), (s["name"], folder)


def test_sets_share_no_seeds_unless_each_declares_the_other():
    sets = registry()["sets"]
    for a, b in itertools.combinations(sets, 2):
        if set(a["seeds"]) & set(b["seeds"]):
            assert b["name"] in a.get("overlaps", []) and a["name"] in b.get("overlaps", []), (
                a["name"],
                b["name"],
            )


def registered_seeds() -> set[int]:
    return {x for s in registry()["sets"] for x in s["seeds"]}


@pytest.mark.parametrize("name", shipped("experiments"))
def test_every_shipped_experiments_streams_are_registered(name):
    exp = load_experiment(name)
    sets = [s for s in registry()["sets"] if set(exp.seeds()) <= set(s["seeds"])]
    assert sets, f"{name}: seeds {exp.seeds()} are in no set of docs/heldout.yaml"


def doc_files() -> list[Path]:
    return [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]


# `ossid experiment ... seed=N` and `ossid demo ... --seed N` on one line of a doc
RUN_SEED = re.compile(r"ossid (?:experiment|demo)\b[^\n`]*?(?:\bseed=|--seed[ =])(\d+)")


def test_every_seed_a_doc_runs_an_experiment_on_is_registered():
    seeds = registered_seeds()
    for path in doc_files():
        for m in RUN_SEED.finditer(path.read_text()):
            assert int(m.group(1)) in seeds, f"{path.name}: seed {m.group(1)} is not registered"
    assert RUN_SEED.search("ossid experiment heldout --out r seed=13200").group(1) == "13200"
