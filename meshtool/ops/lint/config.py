"""Lint configuration: `[tool.meshtool.lint]` of pyproject.toml, or meshtool.toml (`[lint]` or
`[tool.meshtool.lint]`), or a dict of the same keys. Unknown keys and codes are errors (ConfigError,
exit 2). Keys may be written with '-' or '_'.

    select, extend-select, ignore    code selectors: a code (MT301), a prefix (MT3, UV), or ALL
    severity                         {CODE = "error" | "warning" | "info"}
    zero-area, planarity, max-degree, tiny-edge, sliver, small-component, normal-tolerance,
    require-texcoords, require-normals, max-faces, max-positions, max-materials, max-objects
    uv                               uv-check options: resolution, padding, udim, max-stretch, ...
    per-file-ignores                 {GLOB = [selectors]} as ruff's
    per-path                         {GLOB = {any key above}}: overrides for matching files
    allow-outside                    [PATH]: references may also resolve there (as --allow-outside;
                                     relative to the config file's directory)
"""

from __future__ import annotations

import fnmatch
import os
import tomllib
from dataclasses import dataclass, field

from ...errors import MeshtoolError
from .model import REGISTRY, SEVERITIES

DEFAULT_OPTIONS = {
    "zero_area": 1e-12,        # face area <= this x bbox diagonal^2 is zero
    "planarity": 0.01,         # corner distance from the plane / longest side
    "max_degree": 4,
    "tiny_edge": 1e-6,         # side length / bbox diagonal
    "sliver": 1e-3,            # 4 sqrt(3) area / sum of squared sides
    "small_component": 0.01,   # faces / faces of the largest part
    "normal_tolerance": 1e-3,  # | |n| - 1 |
    "require_texcoords": False,
    "require_normals": False,
    "max_faces": None, "max_positions": None, "max_materials": None, "max_objects": None,
    "uv": {},
}
UV_KEYS = ("resolution", "padding", "udim", "max_stretch", "degenerate_tolerance", "seam_tolerance",
           "range_tolerance", "min_coverage", "max_density_spread")
_SELECTION_KEYS = ("select", "extend_select", "ignore", "severity")


class ConfigError(MeshtoolError):
    """A bad lint configuration or code (a usage error: exit 2)."""

    exit_code = 2


def expand(selectors, where: str) -> set[str]:
    """The codes a list of selectors names (ALL, prefixes, codes); ConfigError for one that names none."""
    if isinstance(selectors, str):
        selectors = [s for s in selectors.replace(" ", "").split(",") if s]
    out: set[str] = set()
    for s in selectors:
        if not isinstance(s, str):
            raise ConfigError(f"{where}: {s!r} is not a rule code")
        s = s.strip().upper()
        codes = set(REGISTRY) if s == "ALL" else {c for c in REGISTRY if c.startswith(s)}
        if not codes or not s:
            raise ConfigError(f"{where}: unknown rule code {s!r}")
        out |= codes
    return out


def _kind(key: str):
    default = DEFAULT_OPTIONS[key]
    return (int, float) if isinstance(default, float) else type(default)


def _norm(table: dict, where: str, nested: bool) -> dict:
    out = {}
    for key, value in table.items():
        k = key.replace("-", "_")
        allowed = (set(DEFAULT_OPTIONS) | set(_SELECTION_KEYS)
                   | ({"per_file_ignores", "per_path", "allow_outside"} if nested else set()))
        if k not in allowed:
            raise ConfigError(f"{where}: unknown key {key!r}")
        if k in ("select", "extend_select", "ignore"):
            expand(value, f"{where}.{key}")
        elif k == "severity":
            if not isinstance(value, dict):
                raise ConfigError(f"{where}.severity: must be a table {{CODE = \"error\"}}")
            value = {c.upper(): s for c, s in value.items()}
            for code, sev in value.items():
                if code not in REGISTRY:
                    raise ConfigError(f"{where}.severity: unknown rule code {code!r}")
                if sev not in SEVERITIES:
                    raise ConfigError(f"{where}.severity.{code}: {sev!r} is not one of "
                                      f"{', '.join(SEVERITIES)}")
        elif k == "uv":
            if not isinstance(value, dict):
                raise ConfigError(f"{where}.uv: must be a table")
            value = {u.replace("-", "_"): v for u, v in value.items()}
            bad = [u for u in value if u not in UV_KEYS]
            if bad:
                raise ConfigError(f"{where}.uv: unknown key {bad[0]!r} (have: {', '.join(UV_KEYS)})")
        elif k == "per_file_ignores":
            value = {g: sorted(expand(v, f"{where}.per-file-ignores.{g}")) for g, v in value.items()}
        elif k == "allow_outside":   # paths (relative to the config's directory) references may use
            if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
                raise ConfigError(f"{where}.{key}: must be a list of paths")
        elif k == "per_path":
            value = {g: _norm(v, f"{where}.per-path.{g}", False) for g, v in value.items()}
        elif k in DEFAULT_OPTIONS and DEFAULT_OPTIONS[k] is not None and not isinstance(value, _kind(k)):
            raise ConfigError(f"{where}.{key}: {value!r} is not a {type(DEFAULT_OPTIONS[k]).__name__}")
        out[k] = value
    return out


@dataclass
class LintConfig:
    table: dict = field(default_factory=dict)
    root: str = "."          # the directory per-path globs are relative to
    source: str = "<defaults>"

    @classmethod
    def from_dict(cls, table: dict | None, root: str = ".", source: str = "<config>") -> LintConfig:
        return cls(_norm(table or {}, source, True), root, source)

    @classmethod
    def from_file(cls, path: str) -> LintConfig:
        try:
            with open(path, "rb") as fh:
                doc = tomllib.load(fh)
        except OSError as exc:
            raise ConfigError(f"{path}: {exc.strerror or exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ConfigError(f"{path}: {exc}") from None
        table = _table(doc, path)
        if table is None:
            table = {}
        where = f"{path} [tool.meshtool.lint]" if os.path.basename(path) == "pyproject.toml" else path
        return cls(_norm(table, where, True), os.path.dirname(os.path.abspath(path)), path)

    def resolve(self, path: str | None) -> tuple[set[str], dict[str, str], dict]:
        """(selected codes, severity by code, options) for the file `path`."""
        layers = [self.table]
        for glob, sub in self.table.get("per_path", {}).items():
            if path is not None and _matches(glob, path, self.root):
                layers.append(sub)
        selected = {c for c, r in REGISTRY.items() if r.default}
        severity = {c: r.severity for c, r in REGISTRY.items()}
        options = {**DEFAULT_OPTIONS, "uv": dict(DEFAULT_OPTIONS["uv"])}
        for layer in layers:
            if "select" in layer:
                selected = expand(layer["select"], "select")
            selected |= expand(layer.get("extend_select", []), "extend-select")
            selected -= expand(layer.get("ignore", []), "ignore")
            severity.update(layer.get("severity", {}))
            for k, v in layer.items():
                if k == "uv":
                    options["uv"].update(v)
                elif k in DEFAULT_OPTIONS:
                    options[k] = v
        if options["require_texcoords"]:  # a project requiring texcoords gets uv-check's checks
            selected |= {c for c in REGISTRY if c.startswith("UV")} - _ignored(layers)
        for glob, codes in self.table.get("per_file_ignores", {}).items():
            if path is not None and _matches(glob, path, self.root):
                selected -= set(codes)
        return selected, severity, options


def _ignored(layers) -> set[str]:
    return set().union(*(expand(layer.get("ignore", []), "ignore") for layer in layers))


def _table(doc: dict, path: str):
    tool = doc.get("tool", {}).get("meshtool", {}).get("lint")
    if tool is not None:
        return tool
    return doc.get("lint") if os.path.basename(path) != "pyproject.toml" else None


def _matches(glob: str, path: str, root: str) -> bool:
    absolute = os.path.abspath(path)
    rel = os.path.relpath(absolute, os.path.abspath(root)).replace(os.sep, "/")
    candidates = {rel, path.replace(os.sep, "/"), os.path.basename(path)}
    pattern = glob.replace("**/", "*")
    return any(fnmatch.fnmatchcase(c, glob) or fnmatch.fnmatchcase(c, pattern) for c in candidates)


def find_config(start: str) -> LintConfig:
    """The nearest meshtool.toml, or pyproject.toml with a [tool.meshtool.lint] table, from the
    directory `start` upward; the defaults if there is none."""
    d = os.path.abspath(start)
    while True:
        for name in ("meshtool.toml", "pyproject.toml"):
            candidate = os.path.join(d, name)
            if os.path.isfile(candidate):
                if name == "meshtool.toml":
                    return LintConfig.from_file(candidate)
                try:
                    with open(candidate, "rb") as fh:
                        doc = tomllib.load(fh)
                except (OSError, tomllib.TOMLDecodeError):
                    continue
                if _table(doc, candidate) is not None:
                    return LintConfig.from_file(candidate)
        parent = os.path.dirname(d)
        if parent == d:
            return LintConfig()
        d = parent
