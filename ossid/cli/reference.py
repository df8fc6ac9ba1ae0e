"""docs/config.md, generated from the config dataclasses: every field of the scene config
(``ossid generate``), the recipe (``ossid adapt``, its ``adapt:`` section) and the experiment
file (``ossid experiment``), with its type, default, unit, valid values and the comment that
documents it in the source. ``python -m ossid.cli.reference > docs/config.md`` rewrites
it; a test fails when the committed page is stale.

What each column holds: *default* is the dataclass's (for the recipe: the ``ossid`` recipe's);
*unit* comes from the field's name (``_m`` metres, ``_mm`` millimetres, ``_s`` seconds,
``_px`` pixels, ``_deg`` degrees); *valid* lists the choices a field takes and the checks its
class makes on it (the messages of the ``ConfigError`` its validation raises for that key).
"""

from __future__ import annotations

import dataclasses
import inspect
import re
import sys
import types
import typing

from ossid.experiment.config import ExperimentConfig
from ossid.online.config import ACCEPT_ON, NOISE_KINDS, VARIANTS
from ossid.run.config import RunConfig
from sim.config import GenerateConfig

UNITS = {
    "_m": "m",
    "_mm": "mm",
    "_s": "s",
    "_px": "px",
    "_deg": "deg",
    "_kg_m3": "kg/m^3",
    "_m3": "m^3",
}
# choices of string fields, by class and field (the tuples their validation checks against)
CHOICES = {
    ("AdaptConfig", "variant"): VARIANTS,
    ("AcceptConfig", "quantity"): ACCEPT_ON,
    ("OracleConfig", "noise"): NOISE_KINDS,
    ("RunConfig", "full_frame_sampling"): ("coarse", "equal"),
}
# a literal ConfigError("key", value, "message") or _check(condition, "key", value,
# "message") in a class's source
CHECK = re.compile(r'(?:ConfigError\(|_check\([^,]+,)\s*"(\w+)",[^"]*?"([^"{}]+)"', re.S)


def unit_of(name: str) -> str:
    for suffix, unit in sorted(UNITS.items(), key=lambda kv: -len(kv[0])):
        if name.endswith(suffix):
            return unit
    return ""


def type_name(tp) -> str:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        inner = [type_name(a) for a in args if a is not type(None)]
        return " or ".join(inner) + (" or null" if type(None) in args else "")
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"list of {type_name(args[0])}"
        return "[" + ", ".join(type_name(a) for a in args) + "]"
    if dataclasses.is_dataclass(tp):
        return "section"
    return getattr(tp, "__name__", str(tp))


def field_comments(cls) -> dict[str, str]:
    """The comment lines above each field and its inline comment, from the class's source."""
    try:
        lines = inspect.getsource(cls).splitlines()
    except (OSError, TypeError):
        return {}
    names = {f.name for f in dataclasses.fields(cls)}
    out, pending = {}, []
    for line in lines:
        text = line.strip()
        if text.startswith("#"):
            pending.append(text.lstrip("#").strip())
            continue
        m = re.match(r"(\w+)\s*:", text)
        if m and m.group(1) in names:
            inline = text.split("#", 1)[1].strip() if "  #" in line else ""
            out[m.group(1)] = " ".join([*pending, inline]).strip()
        pending = []
    return out


def checks(cls) -> dict[str, list[str]]:
    try:
        src = inspect.getsource(cls)
    except (OSError, TypeError):
        return {}
    found: dict[str, list[str]] = {}
    for key, msg in CHECK.findall(src):
        if msg not in found.setdefault(key, []):
            found[key].append(msg)
    return found


def default_text(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        value = f.default
    elif f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
        if dataclasses.is_dataclass(value):
            return "(section)"
    else:
        return "(required)"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, tuple):
        return "[" + ", ".join(map(str, value)) + "]"
    return str(value)


def escape(text: str) -> str:
    return text.replace("|", "\\|")


def section(cls, prefix: str, out: list[str], seen: set) -> None:
    """Appends the table of ``cls`` (keys under ``prefix``), then its subsections'."""
    if cls in seen:
        return
    seen.add(cls)
    hints = typing.get_type_hints(cls)
    comments, valid = field_comments(cls), checks(cls)
    title = f"`{prefix}`" if prefix else "top level"
    doc = inspect.getdoc(cls) or ""
    out += [f"### {title} ({cls.__name__})", ""]
    if doc and not doc.startswith(f"{cls.__name__}("):
        out += [" ".join(doc.split("\n\n")[0].split()), ""]
    out += ["| key | type | default | unit | valid | what |", "|---|---|---|---|---|---|"]
    subs = []
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        bare = typing.get_args(tp)[0] if typing.get_origin(tp) is typing.Union else tp
        if dataclasses.is_dataclass(bare):
            subs.append((bare, f"{prefix}.{f.name}" if prefix else f.name))
        rules = []
        if (cls.__name__, f.name) in CHOICES:
            rules.append("one of " + ", ".join(CHOICES[(cls.__name__, f.name)]))
        rules += valid.get(f.name, [])
        cells = (
            f"`{f.name}`",
            type_name(tp),
            f"`{default_text(f)}`",
            unit_of(f.name),
            "; ".join(rules),
            comments.get(f.name, ""),
        )
        out.append("| " + " | ".join(escape(c) for c in cells) + " |")
    out.append("")
    for sub, key in subs:
        section(sub, key, out, seen)


def config_reference() -> str:
    """The text of docs/config.md."""
    out = [
        "# Config reference",
        "",
        "Generated from the config dataclasses by `python -m ossid.cli.reference > "
        "docs/config.md`; a test fails when this page is stale. Every command takes a shipped "
        "name (`scenes/`, `scenes/recipes/`, `scenes/experiments/`) or a YAML file, which may extend another with `base: NAME`, "
        "and `key=value` overrides; an unknown key or a bad value is refused naming the file, "
        "the key and the value.",
        "",
    ]
    for title, cls, what in (
        ("Scene config", GenerateConfig, "`ossid generate SCENE` (shipped: ycbv_novel, ...)"),
        ("Recipe", RunConfig, "`ossid adapt RECIPE` (shipped: ossid, paper, ...)"),
        ("Experiment file", ExperimentConfig, "`ossid experiment EXPERIMENT` (shipped: demo, ...)"),
    ):
        out += [f"## {title}: {what}", ""]
        section(cls, "", out, set())
    return "\n".join(out).rstrip() + "\n"


if __name__ == "__main__":
    sys.stdout.write(config_reference())
