"""Fuzz targets for `meshtool lint`'s configuration and baseline readers (registered in harness.py).

    lint_config(data)     data is a meshtool.toml: LintConfig.from_bytes either refuses it with a
                          ConfigError (exit 2) or gives a configuration that resolves for any path,
                          whose uv options run uv-check's analysis, and that runs every rule it
                          selects on a small mesh, with a plain-JSON report
    lint_baseline(data)   data is a baseline: parse_baseline refuses it (ConfigError) or gives a
                          Counter of (str, str) keys that check_mesh then applies

Anything else that escapes (TypeError, RecursionError, ...) is what the CLI would turn into exit 4.
A ConfigError message must name the file (it is the user's only way to find the mistake).
"""

from __future__ import annotations

import json
from collections import Counter

SOURCE = "fuzz/meshtool.toml"
BASELINE = "fuzz/base.json"
# a small textured mesh with some findings (an open boundary, an unused position), so that rules,
# severities and the baseline all have something to act on; uv rules get real texcoords
MESH_OBJ = (b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 5 5 5\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
            b"f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n")
PATHS = ("fuzz/a.obj", "assets/props/b.obj", "c.obj")


class _Finding(Exception):
    pass


def _mesh():
    from meshtool import parse_obj

    return parse_obj(MESH_OBJ, "fuzz/a.obj")


def _run(config, baseline=None) -> None:
    from meshtool.ops.lint import check_mesh, report
    from meshtool.ops.uv import analyze_uv

    mesh = _mesh()
    results = []
    for path in PATHS:
        selected, severity, options = config.resolve(path)
        if not selected <= set(severity):
            raise _Finding(f"resolve({path!r}) selects codes without a severity")
        # the uv options reach uv-check's analysis only when a UV rule runs: run it always
        analyze_uv(mesh, path=path, **options["uv"])
        # MT307 (libigl's self-intersection test) is slow: the configuration reader is what is fuzzed
        results.append(check_mesh(mesh, _WithoutSlow(config), path=path, data=MESH_OBJ,
                                  max_issues=5, baseline=baseline))
    try:
        json.dumps(report(results), allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise _Finding(f"lint report is not plain JSON: {exc}") from None


class _WithoutSlow:
    """A LintConfig that never selects MT307."""

    def __init__(self, config):
        self.config = config

    def resolve(self, path):
        selected, severity, options = self.config.resolve(path)
        return selected - {"MT307"}, severity, options


def _named(exc, source: str) -> None:
    if source not in str(exc):
        raise _Finding(f"ConfigError does not name the file {source}: {exc}")


def lint_config(data: bytes) -> None:
    from meshtool.ops.lint import ConfigError, LintConfig

    try:
        config = LintConfig.from_bytes(data, SOURCE)
    except ConfigError as exc:
        _named(exc, SOURCE)
        return
    _run(config)


def lint_baseline(data: bytes) -> None:
    from meshtool.ops.lint import ConfigError, LintConfig, parse_baseline

    try:
        keys = parse_baseline(data, BASELINE)
    except ConfigError as exc:
        _named(exc, BASELINE)
        return
    if not isinstance(keys, Counter):
        raise _Finding(f"parse_baseline gave {type(keys).__name__}, not a Counter")
    for key in keys:
        if not (isinstance(key, tuple) and len(key) == 2 and isinstance(key[1], str)
                and (key[0] is None or isinstance(key[0], str))):
            raise _Finding(f"baseline key {key!r} is not (path, fingerprint)")
    _run(LintConfig(), keys)


TARGETS = {"lint_config": lint_config, "lint_baseline": lint_baseline}
MODULES = {"lint_config": ["meshtool.ops.lint.config", "meshtool.ops.lint.schema"],
           "lint_baseline": ["meshtool.ops.lint.baseline", "meshtool.ops.lint.engine"]}

# ---------------------------------------------------------------------------------------- seeds

CONFIG_SEEDS = [
    "[lint]\nmax-faces = 3\n",
    "[tool.meshtool.lint]\nextend-select = [\"UV\", \"MT307\"]\nignore = [\"MT205\"]\n"
    "severity = { MT303 = \"error\", MT404 = \"info\" }\nmax-degree = 4\nplanarity = 0.01\n"
    "tiny-edge = 1e-6\nsliver = 1e-3\nsmall-component = 0.01\nnormal-tolerance = 1e-3\n"
    "require-texcoords = false\nrequire-normals = false\nmax-faces = 200000\nmax-materials = 8\n"
    "uv = { resolution = 2048, padding = 4, max-stretch = 4 }\n"
    "per-file-ignores = { \"assets/terrain/*.obj\" = [\"MT303\"] }\n\n"
    "[tool.meshtool.lint.per-path.\"assets/props/*.obj\"]\nmax-faces = 20000\n"
    "severity = { MT306 = \"error\" }\n",
    "[lint]\nselect = \"MT3,MT4\"\nextend-select = \"UV\"\n",
    "[lint]\nrequire-texcoords = true\nuv = { udim = true, min-coverage = 0.5, "
    "max-density-spread = 2, seam-tolerance = 0.1 }\n",
    "[lint]\nzero-area = 0.5\nmax-positions = 0\nmax-objects = 1\n",
    "[lint]\nper-path = { \"*.obj\" = { select = [\"ALL\"], ignore = [\"MT307\"] } }\n",
    "[lint]\nmax-faces = \"abc\"\n",
    "[lint]\nuv = {max-stretch = \"x\"}\n",
    "[lint]\nper-file-ignores = 5\n",
    "[lint]\nextend-select = 5\n",
    "[lint]\nmax-faces = -5\n",
    "lint = 5\n",
    "[tool]\nmeshtool = 3\n",
    "[lint]\nseverity = { mt301 = \"warning\" }\nuv = { degenerate_tolerance = 0, range_tolerance = 1 }\n",
]
CONFIG_BYTES = [b"[lint]\nmax-faces = 3 # caf\xe9\n", b"a = " + b"[" * 2000 + b"]" * 2000 + b"\n"]


def _baseline_seeds() -> list[bytes]:
    from meshtool.ops.lint import LintConfig, check_mesh, report

    results = [check_mesh(_mesh(), LintConfig({"select": "ALL", "ignore": "MT307"}), path=p,
                          data=MESH_OBJ, max_issues=0) for p in PATHS[:2]]
    doc = report(results)
    out = [json.dumps(doc).encode(), json.dumps(doc, indent=1).encode()]
    out += [json.dumps(v).encode() for v in (
        {"files": []}, {"files": [{"path": "./fuzz/a.obj", "findings": [{"fingerprint": "MT401:x"}]}]},
        {"files": [5]}, {"files": [{"path": 5}]}, {"files": [{"findings": {"a": 1}}]},
        {"files": [{"findings": [{"fingerprint": [1]}]}]}, {"files": [{"findings": [{"code": "MT401"}]}]},
        [], "x", None)]
    out += [b"[" * 3000 + b"]" * 3000, b"{\"files\": [\xff]}", b""]
    return out


def seeds(target: str) -> dict[str, bytes]:
    if target == "lint_config":
        items = [s.encode() for s in CONFIG_SEEDS] + CONFIG_BYTES
    else:
        items = _baseline_seeds()
    return {f"{target}{i:02d}": data for i, data in enumerate(items)}
