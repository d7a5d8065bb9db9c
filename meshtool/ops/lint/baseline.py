"""Lint baselines: an earlier `--format json` report whose findings no longer count.

    parse_baseline(data, source) -> Counter   (path_key, fingerprint) -> how many, from JSON bytes
    load_baseline(doc, source) -> Counter     the same from the parsed document
    path_key(path) -> str                     how a file's path is matched

A baseline names files as lint printed them: paths relative to the directory lint ran in (or
absolute). Both its paths and the inputs' are taken relative to the current directory and
normalised (`./m.obj`, `m.obj`, `sub/../m.obj` and `/abs/dir/m.obj` are one file), so a baseline
made for `m.obj` holds for `./m.obj`; run lint from the same directory as when it was made.
Anything that is not such a report is a ConfigError (exit 2) naming the file and the place in it.
"""

from __future__ import annotations

import json
import os
from collections import Counter

from .schema import ConfigError, show


def path_key(path: str | None) -> str | None:
    """The one spelling of a path a baseline is matched by (standard input stays '<stdin>')."""
    if path is None or path == "<stdin>" or path == "":
        return path
    return os.path.normpath(os.path.abspath(path))


def parse_baseline(data: bytes, source: str) -> Counter:
    try:
        doc = json.loads(data)
    except RecursionError:
        raise ConfigError(f"{source}: nested too deeply to read") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{source}: not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                          f"{exc.start})") from None
    except ValueError as exc:
        raise ConfigError(f"{source}: not JSON: {exc}") from None
    return load_baseline(doc, source)


def _expect(value, kind, where: str, expected: str):
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        raise ConfigError(f"{where}: expected {expected}, got {show(value)}")
    return value


def load_baseline(doc, source: str = "baseline") -> Counter:
    """Counter of (path_key(path), fingerprint) of the findings of an earlier JSON report."""
    if not isinstance(doc, dict) or not isinstance(doc.get("files"), list):
        raise ConfigError(f"{source}: not a meshtool lint JSON report (no 'files' list)")
    keys = Counter()
    for i, entry in enumerate(doc["files"]):
        where = f"{source}: files[{i}]"
        _expect(entry, dict, where, "an object")
        path = entry.get("path")
        if path is not None:
            _expect(path, str, f"{where}.path", "a string")
        findings = _expect(entry.get("findings", []), list, f"{where}.findings", "a list")
        for j, f in enumerate(findings):
            at = f"{where}.findings[{j}]"
            _expect(f, dict, at, "an object")
            fingerprint = f.get("fingerprint") or f.get("code")
            _expect(fingerprint, str, f"{at}.fingerprint", "a string")
            keys[(path_key(path), fingerprint)] += 1
    return keys
