"""The lint data model: rules (a registry with codes, severities and docs) and findings.

    Rule      code, name, severity, summary (one line), docs (a paragraph), check(ctx) -> iterator
              of Hit, default (in the default selection), family
    Hit       what a rule's check yields: element kind and index, message, data, fingerprint
    Finding   a Hit placed in a file: code, severity, message, line, element, data, kind, fingerprint

Codes are stable: MT1xx numbers and indices, MT2xx faces, MT3xx topology, MT4xx attributes and
normals, MT5xx materials and textures, MT6xx budgets, UV0xx uv-check's checks.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

SEVERITIES = ("info", "warning", "error")
SEVERITY_RANK = {name: rank for rank, name in enumerate(SEVERITIES)}
FAMILIES = {"MT1": "numbers and indices", "MT2": "faces", "MT3": "topology",
            "MT4": "attributes and normals", "MT5": "materials and textures", "MT6": "budgets",
            "UV": "texture coordinates (uv-check)"}


@dataclass
class Hit:
    """One problem a rule found. kind: position, texcoord, normal, face, material, mtllib, texture
    or None (the file as a whole); element: its 0-based index among its kind."""

    kind: str | None
    element: int | None
    message: str
    data: dict = field(default_factory=dict)
    fingerprint: str | None = None   # stable identity for baselines (default: kind + element)
    line: int | None = None          # set by rules whose line is not an OBJ element's (MTL lines)
    file: str | None = None          # the file that line is in, when not the OBJ itself


@dataclass
class Rule:
    code: str
    name: str
    severity: str
    summary: str
    docs: str
    check: Callable[..., Iterator[Hit]]
    default: bool = True

    @property
    def family(self) -> str:
        return self.code[:2] if self.code.startswith("UV") else self.code[:3]


@dataclass
class Finding:
    code: str
    severity: str
    message: str
    line: int | None
    element: int | None
    data: dict
    kind: str | None = None
    fingerprint: str = ""
    file: str | None = None

    def as_dict(self) -> dict:
        out = {"code": self.code, "severity": self.severity, "message": self.message, "line": self.line,
               "element": self.element, "kind": self.kind, "data": self.data,
               "fingerprint": self.fingerprint}
        if self.file is not None:
            out["file"] = self.file
        return out


REGISTRY: dict[str, Rule] = {}


def rule(code: str, name: str, severity: str, summary: str, default: bool = True):
    """Register the decorated check function as a rule; its docstring is the rule's docs entry."""

    def register(fn):
        if code in REGISTRY:
            raise ValueError(f"duplicate lint rule code {code}")
        if severity not in SEVERITIES:
            raise ValueError(f"{code}: unknown severity {severity}")
        docs = " ".join((fn.__doc__ or "").split())
        REGISTRY[code] = Rule(code, name, severity, summary, docs, fn, default)
        return fn

    return register


@dataclass
class Many:
    """Many hits of one kind at once: elements (K,) int64 and make(k) -> the Hit of elements[k].

    The engine counts all K and calls make() only for those it lists (--max-issues), so a rule
    finding a million faces costs one numpy pass, not a million objects."""

    kind: str | None
    elements: object
    make: Callable[[int], Hit]

    def __len__(self) -> int:
        return len(self.elements)
