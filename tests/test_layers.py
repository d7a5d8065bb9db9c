"""The layout rules as code: the import contract (pyproject [tool.importlinter]), module sizes and
function lengths (Python and Cython)."""

import ast
import io
import shutil
import subprocess
import sys
import tokenize
from pathlib import Path

import pytest
from conftest import ROOT

import meshtool

PACKAGE = Path(meshtool.__file__).resolve().parent  # the source tree, or the installed wheel
MAX_MODULE_LINES = 500  # a Python module past this has more than one job: split it
# a function past this does several things: name its steps (aim for 80); Cython kernels too, as
# `cdef inline` steps
MAX_FUNCTION_LINES = 150
CYTHON_SUFFIXES = (".pyx", ".pxi", ".pxd")
# `cdef class X(Base):`, `cdef struct`, `cdef extern from ...:` open blocks that are not functions
_NOT_FUNCTIONS = frozenset({"class", "struct", "union", "enum", "extern", "cppclass", "packed",
                            "fused"})


def test_import_contracts_hold():
    """cli -> ops | obj | refs -> core | output -> mesh -> errors; refs never import ops or core;
    nothing below the CLI imports click."""
    exe = Path(sys.executable).with_name("lint-imports")
    if not exe.exists():
        exe = shutil.which("lint-imports")
    if exe is None:
        pytest.skip("import-linter is not installed (it is in the dev extra)")
    proc = subprocess.run([str(exe), "--no-cache"], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert "Contracts: 3 kept, 0 broken." in proc.stdout


def test_python_modules_stay_small():
    sizes = {str(p.relative_to(PACKAGE.parent)): len(p.read_text().splitlines())
             for p in PACKAGE.rglob("*.py")}
    assert len(sizes) > 50
    big = {name: n for name, n in sizes.items() if n > MAX_MODULE_LINES}
    assert not big, f"modules over {MAX_MODULE_LINES} lines: {big}"


def python_functions(text: str):
    """(name, first line, lines) of every function in Python source, nested ones too (by ast:
    from the def line to the last line of its last statement)."""
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node.name, node.lineno, node.end_lineno - node.lineno + 1


def _logical_lines(text: str):
    """(indent, first row, last row, tokens) of each logical line of Python-like source (Cython
    included): a statement whose brackets or strings span rows is one line; comments are not."""
    tokens = []
    skip = {tokenize.NL, tokenize.COMMENT, tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER}
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type == tokenize.NEWLINE:
            if tokens:
                yield tokens[0].start[1], tokens[0].start[0], tokens[-1].end[0], tokens
            tokens = []
        elif tok.type not in skip:
            tokens.append(tok)


def _function_name(words):
    """The name of the def / cdef / cpdef function whose header is `words`, or None (a
    declaration, a cdef block): a header ends in ':' and names the function just before its
    parameters' '(' (after the return type, if any)."""
    if words[0] not in ("def", "cdef", "cpdef") or words[-1] != ":" or len(words) < 4:
        return None
    if words[0] != "def" and words[1] in _NOT_FUNCTIONS:
        return None
    for k in range(2, len(words)):
        if words[k] == "(" and words[k - 1].isidentifier() and words[k - 1] not in ("cdef", "cpdef"):
            return words[k - 1]
    return None


def cython_functions(text: str):
    """(name, first line, lines) of every def / cdef / cpdef function in Cython source, nested
    ones too: its header (which may span lines) and the logical lines after it indented deeper,
    up to the last row of the last of them (blank lines and comments after it do not count)."""
    lines = list(_logical_lines(text))
    for k, (indent, first, last, tokens) in enumerate(lines):
        name = _function_name([t.string for t in tokens])
        if name is None:
            continue
        end = last
        for body_indent, _, body_last, _ in lines[k + 1:]:
            if body_indent <= indent:
                break
            end = body_last
        yield name, first, end - first + 1


def function_lengths(root: Path, suffixes):
    """(file:line, name, lines) of every function in the files under root with those suffixes."""
    for path in sorted(root.rglob("*")):
        if path.suffix in suffixes:
            scan = python_functions if path.suffix == ".py" else cython_functions
            for name, line, n in scan(path.read_text()):
                yield f"{path.relative_to(root.parent)}:{line}", name, n


def long_functions(root: Path, suffixes, limit: int = MAX_FUNCTION_LINES):
    return [f"{where} {name} ({n} lines)" for where, name, n in function_lengths(root, suffixes)
            if n > limit]


@pytest.mark.parametrize("suffixes", [(".py",), CYTHON_SUFFIXES], ids=["python", "cython"])
def test_functions_stay_short(suffixes):
    found = list(function_lengths(PACKAGE, suffixes))
    if not found and suffixes == CYTHON_SUFFIXES:
        pytest.skip("no Cython sources beside the package (an installed wheel ships none)")
    assert len(found) > 200, len(found)  # the scanner sees the functions at all
    long = long_functions(PACKAGE, suffixes)
    assert not long, f"functions over {MAX_FUNCTION_LINES} lines (split them into named steps): {long}"


CYTHON_SAMPLE = '''\
cdef struct Pair:
    int a, b

cdef extern from "<math.h>" nogil:
    double sqrt(double x)

cdef inline double* _first(
    double* a,
    Py_ssize_t n,
) noexcept nogil:  # a signature over four lines, closed at the def's own indent
    cdef double x = 0.0
    cdef void (*fn)(void*) noexcept nogil
    return a

cdef class Thing(object):
    cdef int n

    def method(self):
        """A docstring
whose second line is at column 0."""
        def inner():
            return 1
        return inner()

cpdef (int, int) _pair(int a):
    return a, a
'''


def test_function_scanners_measure_and_flag(tmp_path):
    """The scanners measure multi-line signatures, nested functions and docstrings right, and a
    function over the limit is named with its file and line."""
    found = {name: (line, n) for name, line, n in cython_functions(CYTHON_SAMPLE)}
    assert found == {"_first": (7, 7), "method": (18, 6), "inner": (21, 2), "_pair": (25, 2)}
    body = "".join(f"    x{i} = {i}\n" for i in range(MAX_FUNCTION_LINES))
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "_kernel.pyx").write_text(
        "# a kernel\n\ncdef int long_kernel(int a,\n                     int b) noexcept nogil:\n"
        + body + "    return a\n\n\ncdef int short_one():\n    return 0\n")
    (tmp_path / "pkg" / "mod.py").write_text(
        "def long_python():\n" + body + "\n    def nested():\n        pass\n")
    assert long_functions(tmp_path / "pkg", CYTHON_SUFFIXES) == [
        f"pkg/_kernel.pyx:3 long_kernel ({MAX_FUNCTION_LINES + 3} lines)"]
    assert long_functions(tmp_path / "pkg", (".py",)) == [
        f"pkg/mod.py:1 long_python ({MAX_FUNCTION_LINES + 4} lines)"]
    assert long_functions(tmp_path / "pkg", (".py",), limit=MAX_FUNCTION_LINES + 4) == []
