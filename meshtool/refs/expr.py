"""An independent evaluator of meshtool's formula language, for `implicit --crosscheck`.

    reference_function(text) -> f(x, y, z) -> float   the formula at one point (Python floats)

It shares nothing with meshtool.ops.expr: the text (with '^' read as '**', which has the same
precedence and associativity: -x^2 = -(x^2), 2^-1 = 0.5, 2^3^2 = 2^9) is parsed by Python's own
`ast` module and interpreted over floats and the math module, node by node: no constant folding,
no fast paths, its own shape formulas. Only the node kinds of the language are interpreted; any
other node (an attribute, a subscript, a name outside the language) is refused with ValueError,
so nothing of the text runs as Python. (meshtool has already refused such a formula, exit 3,
before a crosscheck runs.)
"""

from __future__ import annotations

import ast
import math

_SHAPE_PARAMETERS = {"sphere": 1, "box": 3, "torus": 2, "cylinder": 2}
_VARIABLES = ("x", "y", "z")


def reference_function(text: str):
    """f(x, y, z) -> float: the formula `text` at one point."""
    tree = ast.parse(text.replace("^", "**"), mode="eval").body

    def f(x, y, z):
        return _value(tree, {"x": float(x), "y": float(y), "z": float(z), "pi": math.pi})

    return f


def _value(node, env):
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(
            node.value, bool):
        return float(node.value)
    if isinstance(node, ast.Name) and node.id in env:
        return env[node.id]
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _value(node.operand, env)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp):
        a, b = _value(node.left, env), _value(node.right, env)
        if isinstance(node.op, ast.Add):
            return a + b
        if isinstance(node.op, ast.Sub):
            return a - b
        if isinstance(node.op, ast.Mult):
            return a * b
        if isinstance(node.op, ast.Div):
            return _divide(a, b)
        if isinstance(node.op, ast.Pow):
            return _power(a, b)
    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and not node.keywords:
        return _call(node.func.id, [_value(n, env) for n in node.args], env)
    raise ValueError(f"not in the formula language: {ast.dump(node)[:80]}")


def _shape(name, a, x, y, z):
    params, centre = a, (0.0, 0.0, 0.0)
    if len(a) == _SHAPE_PARAMETERS[name] + 3:
        centre, params = a[:3], a[3:]
    px, py, pz = x - centre[0], y - centre[1], z - centre[2]
    if name == "sphere":
        return math.sqrt(px * px + py * py + pz * pz) - params[0]
    if name == "torus":
        return math.hypot(math.hypot(px, py) - params[0], pz) - params[1]
    if name == "box":
        q = [abs(px) - params[0], abs(py) - params[1], abs(pz) - params[2]]
        return math.sqrt(sum(max(c, 0.0) ** 2 for c in q)) + min(max(q), 0.0)
    qr, qz = math.hypot(px, py) - params[0], abs(pz) - params[1]   # cylinder
    return math.hypot(max(qr, 0.0), max(qz, 0.0)) + min(max(qr, qz), 0.0)


_ONE = {"abs": abs, "sqrt": lambda v: math.sqrt(v) if v >= 0 else math.nan,
        "exp": lambda v: math.exp(v) if v < 709.0 else math.inf,
        "log": lambda v: math.log(v) if v > 0 else (-math.inf if v == 0 else math.nan),
        "sin": math.sin, "cos": math.cos, "tan": math.tan, "floor": math.floor}


def _call(name, a, env):
    if name in _SHAPE_PARAMETERS:
        return _shape(name, a, env["x"], env["y"], env["z"])
    if name in ("smooth_union", "smin", "smooth_intersection", "smax"):
        sign = 1.0 if name in ("smooth_union", "smin") else -1.0
        p, q, k = sign * a[0], sign * a[1], max(a[2], 1e-300)
        h = min(max(0.5 + 0.5 * (q - p) / k, 0.0), 1.0)
        return sign * (q * (1 - h) + p * h - k * h * (1 - h))
    if name in _ONE and len(a) == 1:
        return float(_ONE[name](a[0]))
    if name == "atan2":
        return math.atan2(a[0], a[1])
    if name == "min":
        return min(a)
    if name == "max":
        return max(a)
    if name == "clamp":
        return min(max(a[0], a[1]), a[2])
    raise ValueError(f"unknown function {name}")


def _divide(a, b):
    if b == 0:
        return math.nan if a == 0 or a != a else math.copysign(math.inf, a) * math.copysign(1.0, b)
    return a / b


def _power(a, b):
    try:
        r = a ** b
    except (OverflowError, ZeroDivisionError):
        return math.inf
    return math.nan if isinstance(r, complex) else float(r)
