"""The lint configuration's schema: every key, its type and its range, declared once (KEYS, UV_KEYS).

    validate(table, where, nested=True) -> dict   the table with '_' spellings, every value checked;
                                                  ConfigError (exit 2) naming the key otherwise

`where` is the place of the table ("meshtool.toml: [lint]"); a message reads
`meshtool.toml: [lint] max-faces: expected a whole number >= 0, got "abc"`. docs/commands/lint.md
shows the same table (tests/test_lint_config.py checks that it lists every key).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass

from ...errors import UsageError
from .model import REGISTRY, SEVERITIES


class ConfigError(UsageError):
    """A bad lint configuration, baseline or code (a usage error: exit 2)."""


def show(value) -> str:
    """A value as the message quotes it (TOML/JSON spelling; containers by their kind)."""
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return json.dumps(value if len(value) <= 40 else value[:40] + "...", ensure_ascii=False)
    if isinstance(value, int | float):
        return repr(value)
    return type(value).__name__


def fail(where: str, expected: str, value):
    raise ConfigError(f"{where}: expected {expected}, got {show(value)}")


def _range_text(lo, hi) -> str:
    if hi is None:
        return f" >= {lo:g}"
    return f" in [{lo:g}, {hi:g}]"


def number(lo: float = 0.0, hi: float | None = None) -> Callable:
    """A finite int or float in [lo, hi] (not a bool)."""
    expected = "a number" + _range_text(lo, hi)

    def check(value, where):
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            fail(where, expected, value)
        if value < lo or (hi is not None and value > hi):
            fail(where, expected, value)
        return value

    check.expected = expected
    return check


def whole(lo: int = 0) -> Callable:
    """An int >= lo (not a bool, not a float)."""
    expected = f"a whole number >= {lo}"

    def check(value, where):
        if isinstance(value, bool) or not isinstance(value, int) or value < lo:
            fail(where, expected, value)
        return value

    check.expected = expected
    return check


def flag(value, where):
    if not isinstance(value, bool):
        fail(where, "true or false", value)
    return value


flag.expected = "true or false"


def expand(selectors, where: str) -> set[str]:
    """The codes a list of selectors names (ALL, prefixes, codes; or one comma-separated string);
    ConfigError for one that names none or is not a string."""
    if isinstance(selectors, str):
        selectors = [s for s in selectors.replace(" ", "").split(",") if s]
    elif not isinstance(selectors, list | tuple | set | frozenset):
        fail(where, "a list of rule codes (or one comma-separated string)", selectors)
    out: set[str] = set()
    for s in selectors:
        if not isinstance(s, str):
            raise ConfigError(f"{where}: {show(s)} is not a rule code")
        s = s.strip().upper()
        codes = set(REGISTRY) if s == "ALL" else {c for c in REGISTRY if c.startswith(s)}
        if not codes or not s:
            raise ConfigError(f"{where}: unknown rule code {s!r}")
        out |= codes
    return out


def selectors(value, where):
    expand(value, where)
    return value


selectors.expected = "a list of rule codes (or one comma-separated string)"


def _table(value, where) -> dict:
    if not isinstance(value, dict):
        fail(where, "a table", value)
    return value


def severity(value, where):
    out = {}
    for code, sev in _table(value, where).items():
        if not isinstance(code, str) or code.upper() not in REGISTRY:
            raise ConfigError(f"{where}: unknown rule code {code!r}")
        if sev not in SEVERITIES:
            raise ConfigError(f"{where}.{code}: {show(sev)} is not one of {', '.join(SEVERITIES)}")
        out[code.upper()] = sev
    return out


severity.expected = 'a table {CODE = "error", "warning" or "info"}'


def uv(value, where):
    return _keys(_table(value, where), UV_KEYS, where)


uv.expected = "a table of uv-check options (below)"


def per_file_ignores(value, where):
    return {glob: sorted(expand(v, f"{where}.{_quote(glob)}")) for glob, v in _table(value, where).items()}


per_file_ignores.expected = "a table {GLOB = [rule codes]}"


def per_path(value, where):
    return {glob: _keys(_table(sub, f"{where}.{_quote(glob)}"), PER_PATH_KEYS, f"{where}.{_quote(glob)}")
            for glob, sub in _table(value, where).items()}


per_path.expected = "a table {GLOB = {any key but per-path, per-file-ignores}}"


def paths(value, where):
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        fail(where, paths.expected, value)
    return list(value)


paths.expected = "a list of paths"


@dataclass(frozen=True)
class Key:
    name: str          # as written in TOML ('max-faces'; 'max_faces' is accepted too)
    check: Callable    # (value, where) -> the value to keep, or ConfigError
    default: object    # None: unset (no budget, or the selection's own default)
    doc: str

    @property
    def attr(self) -> str:
        return self.name.replace("-", "_")

    @property
    def expected(self) -> str:
        return self.check.expected


KEYS = (
    Key("select", selectors, None, "the rules to run, instead of the default selection"),
    Key("extend-select", selectors, None, "rules to run besides the selection"),
    Key("ignore", selectors, None, "rules not to run"),
    Key("severity", severity, None, "a rule's severity"),
    Key("zero-area", number(), 1e-12, "MT201: face area <= this x bbox diagonal² is zero"),
    Key("planarity", number(), 0.01, "MT204: corner distance from the plane / longest side"),
    Key("max-degree", whole(3), 4, "MT207: most corners a face may have"),
    Key("tiny-edge", number(), 1e-6, "MT208: side length / bbox diagonal"),
    Key("sliver", number(0, 1), 1e-3, "MT209: 4√3·area / Σ side² below this is a sliver"),
    Key("small-component", number(0, 1), 0.01, "MT306: faces / faces of the largest part"),
    Key("normal-tolerance", number(), 1e-3, "MT406: how far a normal's length may be from 1"),
    Key("require-texcoords", flag, False, "every face needs texcoords (and the UV rules run)"),
    Key("require-normals", flag, False, "every face needs normals (MT408)"),
    Key("max-faces", whole(), None, "MT601 budget"),
    Key("max-positions", whole(), None, "MT602 budget"),
    Key("max-materials", whole(), None, "MT603 budget"),
    Key("max-objects", whole(), None, "MT604 budget"),
    Key("uv", uv, None, "uv-check's options for the UV rules"),
    Key("per-file-ignores", per_file_ignores, None, "rules not to run on matching files"),
    Key("per-path", per_path, None, "overrides of the keys above for matching files"),
    Key("allow-outside", paths, None, "paths (relative to the config's directory) an asset's "
        "references may also resolve to, as --allow-outside"),
)
# uv-check's options (the ranges of `meshtool uv-check`'s own options)
UV_KEYS = (
    Key("resolution", whole(1), None, "texture size in pixels (enables UV009)"),
    Key("padding", number(), 4.0, "smallest gap between islands, pixels"),
    Key("udim", flag, False, "UVs span UDIM tiles"),
    Key("max-stretch", number(1), 4.0, "UV008: largest stretch"),
    Key("degenerate-tolerance", number(), 1e-6, "UV003: UV/3D area ratio of a degenerate face"),
    Key("seam-tolerance", number(), 0.01, "UV006: relative UV length difference across a seam"),
    Key("range-tolerance", number(), 1e-6, "UV002: how far outside [0, 1] a texcoord may be"),
    Key("min-coverage", number(0, 1), 0.0, "UV007: least fraction of the square covered"),
    Key("max-density-spread", number(1), None, "UV009: largest max/min texel density"),
)
PER_PATH_KEYS = tuple(k for k in KEYS if k.name not in ("per-path", "per-file-ignores", "allow-outside"))
SELECTION_KEYS = ("select", "extend_select", "ignore", "severity")


def _quote(glob: str) -> str:
    return json.dumps(glob, ensure_ascii=False)


def _keys(table: dict, keys, where: str) -> dict:
    by_attr = {k.attr: k for k in keys}
    out = {}
    for key, value in table.items():
        spec = by_attr.get(key.replace("-", "_")) if isinstance(key, str) else None
        if spec is None:
            raise ConfigError(f"{where}: unknown key {key!r} (have: {', '.join(k.name for k in keys)})")
        out[spec.attr] = spec.check(value, _join(where, key))
    return out


def _join(where: str, key: str) -> str:
    """'f.toml: [lint]' + 'max-faces' -> 'f.toml: [lint] max-faces'; 'f.toml: [lint] uv' +
    'padding' -> 'f.toml: [lint] uv.padding'."""
    return f"{where} {key}" if where.endswith(("]", ":")) else f"{where}.{key}"


def validate(table, where: str) -> dict:
    """The configuration table with every key known and every value checked (see KEYS)."""
    return _keys(_table(table, where), KEYS, where)
