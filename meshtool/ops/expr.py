"""The implicit-function language: a whitelist of arithmetic compiled to numpy, never `eval`.

    compile_expression(text) -> Expression     parse, check, fold constants; raises ExpressionError
                                                (tokens and ExpressionError: meshtool.ops.expr_tokens)
    Expression.evaluate(x, y, z) -> ndarray     the field at broadcastable coordinate arrays

The language (what `meshtool implicit EXPR` accepts):

    numbers     1  2.5  .5  1e-3  3E+2   (ASCII digits 0-9 only)
    variables   x y z, the constant pi
    operators   + - * /, unary + -, powers a^b or a**b (the same; right-associative, and binding
                tighter than unary minus: -x^2 = -(x^2), 2^-1 = 0.5), parentheses
    functions   abs sqrt exp log sin cos tan floor (one argument), atan2(y, x),
                min(a, b, ...) max(a, b, ...) (union and intersection of shapes), clamp(v, lo, hi)
    shapes      signed distances, negative inside (the optional centre cx, cy, cz comes first):
                sphere([cx, cy, cz,] r)
                box([cx, cy, cz,] hx, hy, hz)          half-extents hx, hy, hz
                torus([cx, cy, cz,] R, r)               around the z axis: ring radius R, tube r
                cylinder([cx, cy, cz,] r, h)            axis z, radius r, half-height h (capped)
                smooth_union(a, b, k) = smin(a, b, k)   union rounded over a distance k > 0
                smooth_intersection(a, b, k) = smax(a, b, k)

Everything else is rejected before anything runs, naming the token and its (1-based) column:
attribute access ('.'), subscripts ('['), strings, names other than the above (including any
name with '_' in front, such as __import__), keywords (lambda, for, if, import...), assignment,
comparisons, commas outside a call, and every digit that is not ASCII 0-9 (superscripts such as
'²', circled, fullwidth or Arabic-Indic digits: write x^2, not x²). Limits: an expression of at
most 10000 characters, nesting (parentheses, calls, unary signs, powers) at most 64 deep, and a
constant exponent at most 64 in absolute value (a variable exponent is allowed: numpy evaluates
it in bounded time).

Evaluation is numpy on whatever arrays x, y, z are: with broadcastable (n, 1, 1), (1, m, 1),
(1, 1, k) coordinates the terms that depend on one variable are computed on the small arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from .expr_tokens import MAX_LENGTH, ExpressionError, Token, tokenize

__all__ = ["MAX_DEPTH", "MAX_EXPONENT", "MAX_LENGTH", "Expression", "ExpressionError", "Node",
           "compile_expression", "parse", "tokenize"]

MAX_DEPTH = 64
MAX_EXPONENT = 64.0

VARIABLES = ("x", "y", "z")
CONSTANTS = {"pi": math.pi}


# ---------------------------------------------------------------------------------------------
# syntax tree


@dataclass(frozen=True)
class Node:
    kind: str              # 'num', 'var', 'neg', 'add', 'mul', '^', 'call'
    column: int
    value: float = 0.0     # num
    name: str = ""         # var, call (its name); add, mul (the operators between the operands)
    args: tuple = ()       # operands


def _arity(name):
    """(min, max) argument counts of each function (max None: any number)."""
    return _FUNCTIONS[name][0]


class _Parser:
    def __init__(self, text: str):
        self.text = text
        self.tokens = tokenize(text)
        self.pos = 0
        self.depth = 0

    def peek(self) -> Token:
        tok = self.tokens[self.pos]
        if tok.kind == "bad":
            self.fail(tok.why, tok)
        return tok

    def take(self) -> Token:
        tok = self.peek()
        self.pos += 1
        return tok

    def fail(self, message, tok: Token):
        raise ExpressionError(message, self.text, tok.column, tok.text)

    def enter(self, tok: Token):
        self.depth += 1
        if self.depth > MAX_DEPTH:
            self.fail(f"the expression nests deeper than {MAX_DEPTH} levels", tok)

    def parse(self) -> Node:
        if self.peek().kind == "end":
            self.fail("the expression is empty", self.peek())
        node = self.additive()
        tok = self.peek()
        if tok.kind != "end":
            if tok.text == ",":
                self.fail("',' outside a function call", tok)
            if tok.text == ")":
                self.fail("')' without a matching '('", tok)
            self.fail(f"unexpected {_describe(tok)} (an operator is missing?)", tok)
        return node

    # a chain a + b - c (or a * b / c) is one n-ary node, so a long chain is not a deep tree
    def additive(self) -> Node:
        return self.chain(self.term, ("+", "-"), "add")

    def term(self) -> Node:
        return self.chain(self.unary, ("*", "/"), "mul")

    def chain(self, operand, ops, kind) -> Node:
        first = operand()
        args, signs, column = [first], "", first.column
        while self.peek().kind == "op" and self.peek().text in ops:
            signs += self.take().text
            args.append(operand())
        if not signs:
            return first
        return Node(kind, column, name=signs, args=tuple(args))

    def unary(self) -> Node:
        tok = self.peek()
        if tok.kind == "op" and tok.text in ("+", "-"):
            self.take()
            self.enter(tok)
            operand = self.unary()
            self.depth -= 1
            return operand if tok.text == "+" else Node("neg", tok.column, args=(operand,))
        return self.power()

    def power(self) -> Node:
        base = self.atom()
        tok = self.peek()
        if tok.kind == "op" and tok.text in ("^", "**"):
            self.take()
            self.enter(tok)
            exponent_tok = self.peek()
            exponent = self.unary()  # right-associative; allows 2^-1
            self.depth -= 1
            folded = _fold(exponent)
            if folded is not None and not (abs(folded) <= MAX_EXPONENT):
                self.fail(f"exponent {folded:g} is too large (at most {MAX_EXPONENT:g} in absolute value)",
                          exponent_tok)
            return Node("^", tok.column, args=(base, exponent))
        return base

    def atom(self) -> Node:
        tok = self.take()
        if tok.kind == "number":
            return Node("num", tok.column, value=tok.value)
        if tok.kind == "name":
            is_call = self.tokens[self.pos].text == "(" and self.tokens[self.pos].kind == "op"
            if is_call:
                return self.call(tok)
            if tok.text in VARIABLES:
                return Node("var", tok.column, name=tok.text)
            if tok.text in CONSTANTS:
                return Node("num", tok.column, value=CONSTANTS[tok.text])
            if tok.text in _FUNCTIONS:
                self.fail(f"function '{tok.text}' needs its arguments in parentheses", tok)
            self.fail(f"unknown name '{tok.text}' (variables: x, y, z, pi)", tok)
        if tok.kind == "op" and tok.text == "(":
            self.enter(tok)
            node = self.additive()
            self.depth -= 1
            close = self.take()
            if close.text != ")":
                self.fail(f"')' expected, found {_describe(close)}", close)
            return node
        if tok.kind == "end":
            self.fail("the expression ends too early", tok)
        self.fail(f"unexpected {_describe(tok)}", tok)

    def call(self, name_tok: Token) -> Node:
        name = name_tok.text
        if name not in _FUNCTIONS:
            self.fail(f"unknown function '{name}' (functions: {', '.join(sorted(_FUNCTIONS))})", name_tok)
        open_tok = self.take()
        self.enter(open_tok)
        args = []
        if self.peek().text != ")":
            while True:
                args.append(self.additive())
                sep = self.take()
                if sep.text == ")":
                    break
                if sep.text != ",":
                    self.fail(f"',' or ')' expected in the call of {name}, found {_describe(sep)}", sep)
        else:
            self.take()
        self.depth -= 1
        allowed = _arity(name)
        if len(args) not in allowed and not (allowed[-1] is None and len(args) >= allowed[0]):
            self.fail(f"{name} takes {_arity_text(allowed)}, got {len(args)}", name_tok)
        return Node("call", name_tok.column, name=name, args=tuple(args))


def _describe(tok: Token) -> str:
    if tok.kind == "end":
        return "the end of the expression"
    if tok.kind == "number":
        return f"number {tok.text}"
    if tok.kind == "name":
        return f"name '{tok.text}'"
    return f"'{tok.text}'"


def _arity_text(allowed) -> str:
    if allowed[-1] is None:
        return f"at least {allowed[0]} arguments"
    counts = " or ".join(str(a) for a in allowed)
    return f"{counts} argument{'s' if allowed != (1,) else ''}"


# ---------------------------------------------------------------------------------------------
# functions: (allowed argument counts, numpy implementation)


def _centred(args, n_params):
    """(dx, dy, dz, params) for a shape with an optional leading centre."""
    x, y, z = args[:3]
    rest = args[3:]
    if len(rest) == n_params + 3:
        cx, cy, cz = rest[:3]
        return x - cx, y - cy, z - cz, rest[3:]
    return x, y, z, rest


def _sphere(x, y, z, *a):
    dx, dy, dz, (r,) = _centred((x, y, z, *a), 1)
    return np.sqrt(dx * dx + dy * dy + dz * dz) - r


def _box(x, y, z, *a):
    dx, dy, dz, (hx, hy, hz) = _centred((x, y, z, *a), 3)
    qx, qy, qz = np.abs(dx) - hx, np.abs(dy) - hy, np.abs(dz) - hz
    ox, oy, oz = np.maximum(qx, 0.0), np.maximum(qy, 0.0), np.maximum(qz, 0.0)
    outside = np.sqrt(ox * ox + oy * oy + oz * oz)
    inside = np.minimum(np.maximum(qx, np.maximum(qy, qz)), 0.0)
    return outside + inside


def _torus(x, y, z, *a):
    dx, dy, dz, (big_r, r) = _centred((x, y, z, *a), 2)
    ring = np.sqrt(dx * dx + dy * dy) - big_r
    return np.sqrt(ring * ring + dz * dz) - r


def _cylinder(x, y, z, *a):
    dx, dy, dz, (r, h) = _centred((x, y, z, *a), 2)
    qr = np.sqrt(dx * dx + dy * dy) - r
    qz = np.abs(dz) - h
    orr, oz = np.maximum(qr, 0.0), np.maximum(qz, 0.0)
    return np.sqrt(orr * orr + oz * oz) + np.minimum(np.maximum(qr, qz), 0.0)


def _smooth_union(a, b, k):
    # polynomial smooth minimum (Quilez); k <= 0 degenerates to min
    k = np.maximum(k, 1e-300)
    h = np.clip(0.5 + 0.5 * (b - a) / k, 0.0, 1.0)
    return b + (a - b) * h - k * h * (1.0 - h)


def _smooth_intersection(a, b, k):
    return -_smooth_union(-a, -b, k)


def _min(*a):
    out = a[0]
    for v in a[1:]:
        out = np.minimum(out, v)
    return out


def _max(*a):
    out = a[0]
    for v in a[1:]:
        out = np.maximum(out, v)
    return out


_FUNCTIONS = {
    "abs": ((1,), np.abs),
    "sqrt": ((1,), np.sqrt),
    "exp": ((1,), np.exp),
    "log": ((1,), np.log),
    "sin": ((1,), np.sin),
    "cos": ((1,), np.cos),
    "tan": ((1,), np.tan),
    "floor": ((1,), np.floor),
    "atan2": ((2,), np.arctan2),
    "min": ((2, None), _min),
    "max": ((2, None), _max),
    "clamp": ((3,), lambda v, lo, hi: np.minimum(np.maximum(v, lo), hi)),
    "smooth_union": ((3,), _smooth_union),
    "smin": ((3,), _smooth_union),
    "smooth_intersection": ((3,), _smooth_intersection),
    "smax": ((3,), _smooth_intersection),
    # shapes: the coordinates are passed first, implicitly
    "sphere": ((1, 4), _sphere),
    "box": ((3, 6), _box),
    "torus": ((2, 5), _torus),
    "cylinder": ((2, 5), _cylinder),
}
_SHAPES = {"sphere", "box", "torus", "cylinder"}

_BINARY = {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide, "^": np.power}


def _chain(values, ops):
    out = values[0]
    for op, v in zip(ops, values[1:], strict=True):
        out = _BINARY[op](out, v)
    return out


def _fold(node: Node):
    """The node's value when it depends on no variable (float), else None."""
    if node.kind == "num":
        return node.value
    if node.kind == "var":
        return None
    if node.kind == "call" and node.name in _SHAPES:
        return None
    values = [_fold(a) for a in node.args]
    if any(v is None for v in values):
        return None
    with np.errstate(all="ignore"):
        return float(_apply(node, [np.float64(v) for v in values]))


def _apply(node: Node, values):
    if node.kind == "neg":
        return np.negative(values[0])
    if node.kind in ("add", "mul"):
        return _chain(values, node.name)
    if node.kind == "^":
        return np.power(values[0], values[1])
    return _FUNCTIONS[node.name][1](*values)


# ---------------------------------------------------------------------------------------------
# compilation


def _compile(node: Node):
    """A function (x, y, z) -> value for the node: constants folded, variables looked up."""
    folded = _fold(node)
    if folded is not None:
        return lambda x, y, z, _v=np.float64(folded): _v
    if node.kind == "var":
        index = VARIABLES.index(node.name)
        return lambda x, y, z, _i=index: (x, y, z)[_i]
    parts = [_compile(a) for a in node.args]
    if node.kind == "neg":
        (a,) = parts
        return lambda x, y, z: np.negative(a(x, y, z))
    if node.kind in ("add", "mul"):
        ops = node.name
        return lambda x, y, z: _chain([p(x, y, z) for p in parts], ops)
    if node.kind == "^":
        a, b = parts
        exponent = _fold(node.args[1])
        if exponent == 2.0:  # x^2 as a product: exact and much faster than pow
            return lambda x, y, z: _square(a(x, y, z))
        return lambda x, y, z: np.power(a(x, y, z), b(x, y, z))
    fn = _FUNCTIONS[node.name][1]
    if node.name in _SHAPES:
        return lambda x, y, z: fn(x, y, z, *(p(x, y, z) for p in parts))
    return lambda x, y, z: fn(*(p(x, y, z) for p in parts))


def _square(v):
    return v * v


@dataclass
class Expression:
    """A checked, compiled expression. evaluate(x, y, z) broadcasts like numpy."""

    text: str
    tree: Node
    variables: frozenset

    def __post_init__(self):
        self._fn = _compile(self.tree)

    def evaluate(self, x, y, z) -> np.ndarray:
        """float64 array of the broadcast shape of x, y, z (numpy warnings silenced: a non-finite
        value is the caller's to report)."""
        x, y, z = (np.asarray(v, dtype=np.float64) for v in (x, y, z))
        with np.errstate(all="ignore"):
            value = self._fn(x, y, z)
        shape = np.broadcast_shapes(x.shape, y.shape, z.shape)
        value = np.asarray(value, dtype=np.float64)
        if value.shape != shape:
            value = np.broadcast_to(value, shape)
        return value


def _variables(node: Node) -> set:
    if node.kind == "var":
        return {node.name}
    out = set()
    if node.kind == "call" and node.name in _SHAPES:
        out |= set(VARIABLES)
    for a in node.args:
        out |= _variables(a)
    return out


def parse(text: str) -> Node:
    """The syntax tree of `text` (ExpressionError when it is not in the language)."""
    if not isinstance(text, str):
        raise InputError(f"the expression must be text, got {type(text).__name__}", "expression")
    return _Parser(text).parse()


def compile_expression(text: str) -> Expression:
    """Parse and compile `text`; nothing of it is executed as Python."""
    tree = parse(text)
    return Expression(text, tree, frozenset(_variables(tree)))
