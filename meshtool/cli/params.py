"""The option types and callbacks of numbers and names the commands share.

    FLOAT                          a float option that takes ASCII numbers only (not '1_0', '٣')
    parse_numbers(text, counts)    '1,2,3' (or '1 2 3') -> [1.0, 2.0, 3.0], a usage error otherwise
    numbers_callback(counts, what) an option callback doing parse_numbers
    NumbersType, RotateType, ShearType   transform's step values (X,Y,Z; AXIS,DEG; AB,K)
    names_callback(known)          NAME[,NAME] options, repeatable (uv-check's --warn, --fail)
"""

from __future__ import annotations

import re

import click

_ASCII_NUMBER = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?|[+-]?(?:inf|nan)", re.I)


class AsciiFloat(click.ParamType):
    """A float option that, unlike click's FLOAT, refuses '1_0' and non-ASCII digits."""

    name = "float"

    def convert(self, value, param, ctx):
        if isinstance(value, float):
            return value
        text = str(value).strip()
        if not _ASCII_NUMBER.fullmatch(text):
            self.fail(f"{value!r} is not a number (ASCII digits only)", param, ctx)
        return float(text)


FLOAT = AsciiFloat()


def parse_numbers(text: str, counts, what: str, ctx=None, param=None) -> list[float]:
    """'1,2,3' (or '1 2 3') -> [1.0, 2.0, 3.0]; a usage error naming `what` unless there are
    len in `counts` numbers."""
    parts = [p for p in text.replace(",", " ").split() if p]
    # float() also takes '1_0' and non-ASCII digits ('٣', '３'): only plain ASCII numbers are numbers
    if not all(_ASCII_NUMBER.fullmatch(p) for p in parts):
        raise click.BadParameter(f"'{text}': {what}", ctx=ctx, param=param)
    try:
        values = [float(p) for p in parts]
    except ValueError:
        raise click.BadParameter(f"'{text}': {what}", ctx=ctx, param=param) from None
    if len(values) not in counts:
        raise click.BadParameter(f"'{text}': {what}", ctx=ctx, param=param)
    return values


def numbers_callback(counts, what: str):
    """A click option callback parsing a comma list with parse_numbers (None stays None)."""

    def callback(ctx, param, value):
        return None if value is None else parse_numbers(value, counts, what, ctx, param)

    return callback


class NumbersType(click.ParamType):
    """Comma- (or space-) separated numbers, as many as one of `counts`."""

    def __init__(self, counts, what, metavar):
        self.counts, self.what, self.metavar = counts, what, metavar
        self.name = metavar

    def get_metavar(self, param, ctx=None):
        return self.metavar

    def convert(self, value, param, ctx):
        if isinstance(value, (list, tuple)):
            return value
        return parse_numbers(value, self.counts, self.what, ctx, param)


class RotateType(click.ParamType):
    name = "AXIS,DEG"

    def get_metavar(self, param, ctx=None):
        return "AXIS,DEG"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        head, _, rest = value.partition(",")
        if head.strip().lower() in ("x", "y", "z"):
            deg = parse_numbers(rest, (1,), "expected AXIS,DEGREES with AXIS x, y or z", ctx, param)
            return (head.strip().lower(), deg[0])
        nums = parse_numbers(value, (4,), "expected x|y|z,DEGREES or AX,AY,AZ,DEGREES", ctx, param)
        if not any(nums[:3]):
            self.fail(f"'{value}': the rotation axis (0, 0, 0) has no direction", param, ctx)
        return (tuple(nums[:3]), nums[3])


class ShearType(click.ParamType):
    name = "AB,K"

    def get_metavar(self, param, ctx=None):
        return "AB,K"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        axes, _, rest = value.partition(",")
        axes = axes.strip().lower()
        if len(axes) != 2 or any(a not in "xyz" for a in axes) or axes[0] == axes[1]:
            self.fail(f"'{value}': expected AB,K with A, B two different axes of x, y, z "
                      "(a += K * b)", param, ctx)
        k = parse_numbers(rest, (1,), "expected AB,K (for example xy,0.5: x += 0.5 y)", ctx, param)
        return (axes, k[0])


def names_callback(known, what: str = "check"):
    """A callback for a repeatable NAME[,NAME] option: the names (dashes read as underscores), each
    one of `known`, as a tuple; an unknown one is a usage error listing them."""

    def callback(ctx, param, values):
        out = []
        for value in values:
            for name in value.replace(" ", "").split(","):
                if not name:
                    continue
                name = name.replace("-", "_")
                if name not in known:
                    raise click.BadParameter(f"unknown {what} {name!r} (have: {', '.join(known)})")
                out.append(name)
        return tuple(out)

    return callback
