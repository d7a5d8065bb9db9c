"""The implicit-function language: values, precedence, shapes, and everything it must refuse."""

from __future__ import annotations

import builtins
import math

import numpy as np
import pytest

from meshtool.errors import InputError
from meshtool.ops.expr import ExpressionError, compile_expression, parse

P = (np.array([0.3, -1.2, 2.0]), np.array([0.1, 0.5, -0.7]), np.array([-0.4, 0.9, 0.25]))


def ev(text, x=P[0], y=P[1], z=P[2]):
    return compile_expression(text).evaluate(x, y, z)


@pytest.mark.parametrize("text, expected", [
    ("x*x + y*y + z*z - 1", lambda x, y, z: x * x + y * y + z * z - 1),
    ("2 + 3 * 4 - 6 / 3", lambda x, y, z: 12.0 + 0 * x),
    ("-x^2", lambda x, y, z: -(x ** 2)),
    ("-x**2", lambda x, y, z: -(x ** 2)),
    ("2^3^2", lambda x, y, z: 512.0 + 0 * x),
    ("2**-1 + abs(x)^0.5^2", lambda x, y, z: 0.5 + np.abs(x) ** 0.25),
    ("(x + y) * z", lambda x, y, z: (x + y) * z),
    ("x - y - z", lambda x, y, z: x - y - z),
    ("x / y / z", lambda x, y, z: x / y / z),
    ("abs(x) + sqrt(abs(y)) + exp(z) + log(abs(x) + 1)",
     lambda x, y, z: np.abs(x) + np.sqrt(np.abs(y)) + np.exp(z) + np.log(np.abs(x) + 1)),
    ("sin(x) * cos(y) + tan(z) + floor(3.7 * x)",
     lambda x, y, z: np.sin(x) * np.cos(y) + np.tan(z) + np.floor(3.7 * x)),
    ("atan2(y, x)", lambda x, y, z: np.arctan2(y, x)),
    ("min(x, y, z) + max(x, y)", lambda x, y, z: np.minimum(np.minimum(x, y), z) + np.maximum(x, y)),
    ("clamp(x, -1, 1)", lambda x, y, z: np.clip(x, -1, 1)),
    ("pi * 1e-1 + .5 + 1E+2", lambda x, y, z: math.pi * 0.1 + 0.5 + 100 + 0 * x),
    ("sphere(1)", lambda x, y, z: np.sqrt(x * x + y * y + z * z) - 1),
    ("sphere(1, 2, 3, 0.5)", lambda x, y, z: np.sqrt((x - 1) ** 2 + (y - 2) ** 2 + (z - 3) ** 2) - 0.5),
    ("torus(1, 0.25)", lambda x, y, z: np.sqrt((np.sqrt(x * x + y * y) - 1) ** 2 + z * z) - 0.25),
])
def test_values(text, expected):
    assert np.allclose(ev(text), expected(*P), rtol=1e-14, atol=1e-14, equal_nan=True)


def test_box_and_cylinder_are_signed_distances():
    # inside the box: minus the distance to the nearest face; outside a corner: the corner distance
    assert ev("box(1, 2, 3)", 0.5, 0.0, 0.0) == pytest.approx(-0.5)
    assert ev("box(1, 2, 3)", 2.0, 3.0, 3.0) == pytest.approx(math.sqrt(2))
    assert ev("box(10, 10, 10, 1, 1, 1)", 10.0, 10.0, 12.0) == pytest.approx(1.0)
    assert ev("cylinder(1, 2)", 0.0, 0.5, 0.0) == pytest.approx(-0.5)
    assert ev("cylinder(1, 2)", 0.0, 0.0, 2.5) == pytest.approx(0.5)
    assert ev("cylinder(1, 2)", 2.0, 0.0, 3.0) == pytest.approx(math.sqrt(2))


def test_smooth_union_and_intersection():
    a, b = "sphere(-0.5, 0, 0, 0.6)", "sphere(0.5, 0, 0, 0.6)"
    x = np.linspace(-1.5, 1.5, 31)
    y = z = np.zeros_like(x)
    s = ev(f"smooth_union({a}, {b}, 0.3)", x, y, z)
    hard = ev(f"min({a}, {b})", x, y, z)
    assert (s <= hard + 1e-15).all() and (hard - s).max() == pytest.approx(0.3 / 4)
    assert np.array_equal(s, ev(f"smin({a}, {b}, 0.3)", x, y, z))
    assert np.allclose(ev(f"smooth_intersection({a}, {b}, 0.3)", x, y, z),
                       -ev(f"smin(-({a}), -({b}), 0.3)", x, y, z))


def test_broadcasting_and_constants():
    e = compile_expression("x + 2 * y")
    out = e.evaluate(np.arange(3.0)[:, None, None], np.arange(4.0)[None, :, None], np.zeros((1, 1, 5)))
    assert out.shape == (3, 4, 5) and out[2, 3, 4] == 8.0
    c = compile_expression("2 * pi")
    assert c.variables == frozenset()
    assert c.evaluate(np.zeros((2, 2)), 0.0, 0.0).shape == (2, 2)
    assert compile_expression("sphere(1)").variables == {"x", "y", "z"}


def test_long_chains_are_not_deep_trees():
    text = " + ".join(["x"] * 2000)
    assert ev(text, 1.0, 0.0, 0.0) == 2000.0
    assert ev(" * ".join(["1.001"] * 1000), 0.0, 0.0, 0.0) == pytest.approx(1.001 ** 1000)


REJECTED = [
    # text, column, token, message fragment
    ("x.real", 2, ".", "attribute access"),
    ("(x).__class__", 4, ".", "attribute access"),
    ("os.system('ls')", 1, "os", "unknown name 'os'"),
    ("__import__('os').system('touch PWNED')", 1, "__import__", "no names starting with '_'"),
    ("x + __builtins__", 5, "__builtins__", "no names starting with '_'"),
    ("lambda: 0", 1, "lambda", "keyword 'lambda'"),
    ("x[0]", 2, "[", "subscripts"),
    ("[x for x in y]", 1, "[", "subscripts"),
    ("sin(x) if x else y", 8, "if", "keyword 'if'"),
    ("'abc'", 1, "'", "strings"),
    ('x + "a"', 5, '"', "strings"),
    ("eval(x)", 1, "eval", "unknown function 'eval'"),
    ("exec(x)", 1, "exec", "unknown function 'exec'"),
    ("open(x)", 1, "open", "unknown function 'open'"),
    ("q + 1", 1, "q", "unknown name 'q'"),
    ("x = 1", 3, "=", "assignment"),
    ("x < 1", 3, "<", "comparisons"),
    ("x; y", 2, ";", "only one expression"),
    ("x, y", 2, ",", "outside a function call"),
    ("{x}", 1, "{", "braces"),
    ("x @ y", 3, "@", "'@'"),
    ("x ^ 100", 5, "100", "exponent 100 is too large"),
    ("x ** 1e9", 6, "1e9", "exponent 1e+09 is too large"),
    ("2^2^2^2^2", 3, "2", "exponent 65536 is too large"),
    ("x^(-70)", 3, "(", "exponent -70 is too large"),
    ("(" * 65 + "x" + ")" * 65, 65, "(", "nests deeper than 64"),
    ("-" * 65 + "x", 65, "-", "nests deeper than 64"),
    ("sin(" * 65 + "x" + ")" * 65, 260, "(", "nests deeper than 64"),
    ("sin(x, y)", 1, "sin", "sin takes 1 argument, got 2"),
    ("min(x)", 1, "min", "at least 2 arguments"),
    ("sphere(1, 2)", 1, "sphere", "sphere takes 1 or 4 arguments, got 2"),
    ("sin", 1, "sin", "needs its arguments in parentheses"),
    ("x y", 3, "y", "an operator is missing"),
    ("(x", 3, "", "')' expected"),
    ("x)", 2, ")", "without a matching '('"),
    ("x +", 4, "", "ends too early"),
    ("", 1, "", "empty"),
    ("   ", 4, "", "empty"),
    ("x é", 3, "é", "character 'é'"),
    # only ASCII digits are numbers (str.isdigit() and '\\d' accept all of these)
    ("x²+y^2+z^2-1", 2, "²", "superscript '²' is not allowed: write powers with '^' (x^2, not x²)"),
    ("x+①", 3, "①", "'①' (CIRCLED DIGIT ONE) is not a number here: only the ASCII digits 0-9 are"),
    ("x+٣", 3, "٣", "'٣' (ARABIC-INDIC DIGIT THREE) is not a number here"),
    ("٣.5 * x", 1, "٣", "ARABIC-INDIC DIGIT THREE"),
    ("x + ３", 5, "３", "'３' (FULLWIDTH DIGIT THREE) is not a number here"),
    ("2.٣ + x", 3, "٣", "ARABIC-INDIC DIGIT THREE"),
    ("1e٣", 2, "e", "unexpected name 'e'"),
    ("x + ½", 5, "½", "'½' (VULGAR FRACTION ONE HALF) is not a number here"),
]


def test_every_unicode_digit_is_refused_with_its_column():
    import sys
    import unicodedata

    digits = [chr(c) for c in range(sys.maxunicode + 1)
              if chr(c).isdigit() or chr(c).isnumeric() or unicodedata.numeric(chr(c), None) is not None]
    digits = [d for d in digits if d not in "0123456789"]
    assert len(digits) > 1000
    for d in digits:
        with pytest.raises(ExpressionError) as info:
            compile_expression("x + " + d)
        assert (info.value.column, info.value.token) == (5, d), d


@pytest.mark.parametrize("text, column, token, fragment", REJECTED)
def test_rejected_with_token_and_column(text, column, token, fragment):
    with pytest.raises(ExpressionError) as info:
        compile_expression(text)
    err = info.value
    assert isinstance(err, InputError)
    assert (err.column, err.token) == (column, token)
    assert fragment in str(err)
    assert f"column {column}:" in str(err)
    lines = str(err).splitlines()
    if len(text) <= 200:   # the caret points at the column
        assert lines[2].index("^") - 4 == column - 1


def test_too_long():
    with pytest.raises(ExpressionError, match="longer than 10000 characters"):
        compile_expression("x+" * 6000 + "x")


def test_rejected_code_has_no_side_effect(tmp_path, monkeypatch):
    target = tmp_path / "pwned"
    attempts = [
        f"__import__('os').system('touch {target}')",
        f"exec(\"open('{target}', 'w')\")",
        f"eval(\"__import__('os').system('touch {target}')\")",
        f"x + open('{target}', 'w')",
        "(lambda: __import__('os'))()",
        f"[__import__('os').system('touch {target}') for _ in x]",
        "x.__class__.__base__.__subclasses__()",
    ]
    for text in attempts:
        with pytest.raises(ExpressionError):
            compile_expression(text)
    assert not target.exists()


def test_nothing_is_evaluated_as_python(monkeypatch):
    calls = []

    def forbidden(*args, **kwargs):
        calls.append(args)
        raise AssertionError("eval/exec/compile called")

    with monkeypatch.context() as patch:
        for name in ("eval", "exec", "compile"):
            patch.setattr(builtins, name, forbidden)
        value = float(ev("min(sphere(1), box(0.5, 0.5, 2)) + 2^-1", 0.0, 0.0, 0.0))
    assert calls == []
    assert value == pytest.approx(-0.5)


def test_parse_tree_and_bad_type():
    tree = parse("1 + 2 * x")
    assert tree.kind == "add" and tree.args[1].kind == "mul"
    with pytest.raises(InputError, match="must be text"):
        parse(42)


@pytest.mark.parametrize("text", [
    "x*x + y*y + z*z - 1",
    "-x^2 + 2^-y - (x - y - z) / 3",
    "smooth_union(torus(1, 0.3), sphere(0, 0, 0.4, 0.75), 0.2) + 0.01*cos(9*x)^3",
    "max(box(0.2, 0.1, 0, 1, 1, 1), -cylinder(0.4, 2)) - clamp(atan2(y, x), -1, 1) * floor(3*z)",
    "smax(sphere(1), -sphere(0.5, 0, 0, 0.5), 0.1) * exp(-abs(x)) + log(1 + x^2) + tan(0.3*y)",
    "min(x, y, z, 0.5) + max(x, -y) + sqrt(x^2 + 1) * pi",
])
def test_compiled_numpy_agrees_with_the_scalar_reference_interpreter(text):
    from meshtool.refs.expr import reference_function

    rng = np.random.default_rng(3)
    pts = rng.uniform(-1.5, 1.5, (200, 3))
    e = compile_expression(text)
    ours = e.evaluate(pts[:, 0], pts[:, 1], pts[:, 2])
    at = reference_function(text)   # its own parser (Python's ast) and interpreter (math module)
    ref = np.array([at(*p) for p in pts.tolist()])
    assert np.allclose(ours, ref, rtol=1e-13, atol=1e-13)


def test_reference_interpreter_reads_powers_as_meshtool_does_and_runs_nothing_else():
    from meshtool.refs.expr import reference_function

    for text, value in (("2^3^2", 512.0), ("-2^2", -4.0), ("2^-1", 0.5), ("2**-1 * 4", 2.0),
                        ("-x^2 + pi", math.pi - 9.0)):
        assert reference_function(text)(3.0, 0.0, 0.0) == value
        assert compile_expression(text).evaluate(3.0, 0.0, 0.0) == value
    for text in ("x.real", "__import__('os')", "x[0]", "sin(x=1)"):
        with pytest.raises(ValueError, match="not in the formula language"):
            reference_function(text)(1.0, 2.0, 3.0)
