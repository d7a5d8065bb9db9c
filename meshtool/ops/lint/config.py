"""Lint configuration: `[tool.meshtool.lint]` of pyproject.toml, or meshtool.toml (`[lint]` or
`[tool.meshtool.lint]`), given as the file's bytes, or a dict of the same keys (the files layer,
meshtool.files.lint_inputs, finds and reads the file). Every key, its type, range and default is
declared once in schema.KEYS (docs/commands/lint.md has the table); a key it does not know, a value
of the wrong type or range, a file that is not UTF-8 or not TOML is a ConfigError (exit 2) naming
the file, the table and the key. Keys may be written with '-' or '_'.

    LintConfig.from_bytes(data, path) / from_dict(table)
    config.resolve(path) -> (selected codes, severity by code, options) for one input
    declares_lint(data, path) -> bool   whether a pyproject.toml's bytes hold [tool.meshtool.lint]
"""

from __future__ import annotations

import fnmatch
import os
import tomllib
from dataclasses import dataclass, field

from .model import REGISTRY
from .schema import KEYS, SELECTION_KEYS, ConfigError, expand, validate
from .schema import UV_KEYS as _UV_KEYS

# every key's type, range and default: schema.KEYS (declared once; validate() checks a table by it)
DEFAULT_OPTIONS = {k.attr: k.default for k in KEYS if k.attr not in SELECTION_KEYS
                   and k.attr not in ("per_file_ignores", "per_path", "allow_outside")}
DEFAULT_OPTIONS["uv"] = {}
UV_KEYS = tuple(k.attr for k in _UV_KEYS)


@dataclass
class LintConfig:
    table: dict = field(default_factory=dict)
    root: str = "."          # the directory per-path globs are relative to
    source: str = "<defaults>"

    @classmethod
    def from_dict(cls, table: dict | None, root: str = ".", source: str = "<config>") -> LintConfig:
        return cls(validate(table or {}, f"{source}:"), root, source)

    @classmethod
    def from_bytes(cls, data: bytes, path: str) -> LintConfig:
        """The configuration in the TOML text `data` of the file `path` (its directory roots the
        per-path globs); ConfigError (exit 2) naming the file, and the key, for anything wrong."""
        found = _table(_parse_toml(data, path), path)
        if found is None:
            return cls({}, os.path.dirname(os.path.abspath(path)), path)
        name, table = found
        return cls(validate(table, f"{path}: [{name}]"), os.path.dirname(os.path.abspath(path)), path)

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


def _parse_toml(data: bytes, path: str) -> dict:
    try:
        return tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                          f"{exc.start})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{path}: {exc}") from None
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply to read") from None


def _table(doc: dict, path: str) -> tuple[str, dict] | None:
    """("tool.meshtool.lint" or "lint", the table) of a parsed file; None when it has none (a
    pyproject.toml reads only [tool.meshtool.lint]). A key on the way that is not a table is an error."""
    names = [("tool", "meshtool", "lint")]
    if os.path.basename(path) != "pyproject.toml":
        names.append(("lint",))
    for keys in names:
        node = doc
        for i, key in enumerate(keys):
            if key not in node:
                node = None
                break
            node = node[key]
            if not isinstance(node, dict):
                validate(node, f"{path}: [{'.'.join(keys[:i + 1])}]")  # says: expected a table
        if node is not None:
            return ".".join(keys), node
    return None


def _matches(glob: str, path: str, root: str) -> bool:
    absolute = os.path.abspath(path)
    rel = os.path.relpath(absolute, os.path.abspath(root)).replace(os.sep, "/")
    candidates = {rel, path.replace(os.sep, "/"), os.path.basename(path)}
    pattern = glob.replace("**/", "*")
    return any(fnmatch.fnmatchcase(c, glob) or fnmatch.fnmatchcase(c, pattern) for c in candidates)


def declares_lint(data: bytes, path: str) -> bool:
    """Whether the TOML text `data` of the file `path` has a lint table (a pyproject.toml only
    [tool.meshtool.lint]); False for text that is not TOML or not UTF-8 (a project's broken
    pyproject.toml is not ours). A key on the way that is not a table is a ConfigError."""
    try:
        doc = _parse_toml(data, path)
    except ConfigError:
        return False
    return _table(doc, path) is not None
