"""meshtool lint: a mesh validator for CI. Rules with stable codes run over one shared context.

    lint(mesh, config=None, path=None, data=None, base_dir=None, backend="auto") -> list[Finding]

config: a LintConfig, a dict of `[tool.meshtool.lint]` keys, or None (the defaults). data: the
OBJ's bytes, for line numbers; base_dir: the OBJ's directory, for the material/texture rules
(without it they are skipped). The rule table: REGISTRY (code -> Rule); docs: each rule's `docs`.
"""

from __future__ import annotations

from .baseline import parse_baseline, path_key
from .config import DEFAULT_OPTIONS, ConfigError, LintConfig, expand, find_config
from .engine import check_mesh, file_report, load_baseline, report
from .model import REGISTRY, SEVERITIES, Finding, Rule

__all__ = ["DEFAULT_OPTIONS", "REGISTRY", "SEVERITIES", "ConfigError", "Finding", "LintConfig", "Rule",
           "check_mesh", "expand", "file_report", "find_config", "lint", "load_baseline", "parse_baseline",
           "path_key", "report"]


def lint(mesh, config=None, path: str | None = None, data=None, base_dir: str | None = None,
         backend: str = "auto") -> list[Finding]:
    """Every finding of the selected rules on `mesh` (none listed beyond: all are returned);
    backend: meshtool.core.native.BACKENDS (the native kernels or numpy: the same findings)."""
    if isinstance(config, dict):
        config = LintConfig.from_dict(config)
    return check_mesh(mesh, config, path=path, data=data, base_dir=base_dir, backend=backend).findings
