"""The tokens of the implicit-function language (see meshtool.ops.expr) and its error type.

    tokenize(text) -> list[Token]   ending at the first thing not in the language (a 'bad' token)
    ExpressionError                 a rejected expression, naming the column and the token
"""

from __future__ import annotations

import keyword
import re
import unicodedata
from dataclasses import dataclass

from ..errors import InputError

MAX_LENGTH = 10000

class ExpressionError(InputError):
    """A rejected expression; `column` (1-based) and `token` say where and what."""

    def __init__(self, message: str, text: str, column: int, token: str):
        self.column = column
        self.token = token
        self.text = text
        shown = text if len(text) <= 200 else text[max(0, column - 100): column + 100]
        caret_at = column - 1 if len(text) <= 200 else min(column - 1, 99)
        detail = f"column {column}: {message}\n    {shown}\n    {' ' * caret_at}^"
        super().__init__(detail, "expression")


# ---------------------------------------------------------------------------------------------
# tokens


@dataclass(frozen=True)
class Token:
    kind: str      # 'number', 'name', 'op', 'end', or 'bad' (text not in the language; why)
    text: str
    column: int    # 1-based
    value: float = 0.0
    why: str = ""


# ASCII only: '\d' and str.isdigit() also accept '²', '①', Arabic-Indic and fullwidth digits
_DIGITS = frozenset("0123456789")
_NUMBER = re.compile(r"([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?")
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_OPERATORS = ("**", "+", "-", "*", "/", "^", "(", ")", ",")
_WHY = {
    ".": "attribute access ('.') is not allowed",
    "[": "subscripts and lists ('[') are not allowed",
    "]": "subscripts and lists (']') are not allowed",
    "{": "braces are not allowed",
    "}": "braces are not allowed",
    "=": "assignment and comparison are not allowed",
    "<": "comparisons are not allowed",
    ">": "comparisons are not allowed",
    "!": "'!' is not allowed",
    ";": "only one expression is allowed (no ';')",
    ":": "':' is not allowed (no slices, lambdas or annotations)",
    "'": "strings are not allowed",
    '"': "strings are not allowed",
    "%": "'%' is not supported",
    "@": "'@' is not allowed",
    "&": "'&' is not allowed (use min/max for intersection/union)",
    "|": "'|' is not allowed (use min/max for union/intersection)",
    "~": "'~' is not allowed",
    "\\": "'\\' is not allowed",
    "#": "comments are not allowed",
    "$": "'$' is not allowed",
    "`": "'`' is not allowed",
}


def tokenize(text: str) -> list[Token]:
    """Tokens of `text`, ending at the first thing that is not in the language (a 'bad' token,
    which the parser reports when it gets there, so errors come in reading order)."""
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"the expression is longer than {MAX_LENGTH} characters", text[:MAX_LENGTH],
                              MAX_LENGTH, "")
    tokens = []
    i, n = 0, len(text)
    while i < n:
        ch = text[i]
        col = i + 1
        if ch in " \t\r\n":
            i += 1
            continue
        if ch in _DIGITS or (ch == "." and i + 1 < n and text[i + 1] in _DIGITS):
            m = _NUMBER.match(text, i)
            tokens.append(Token("number", m.group(0), col, float(m.group(0))))
            i = m.end()
            continue
        if ch.isascii() and (ch.isalpha() or ch == "_"):
            m = _NAME.match(text, i)
            name = m.group(0)
            if name.startswith("_"):
                tokens.append(Token("bad", name, col, why=f"name '{name}' is not allowed (no names "
                                                            "starting with '_')"))
                break
            if keyword.iskeyword(name) or keyword.issoftkeyword(name):
                tokens.append(Token("bad", name, col, why=f"keyword '{name}' is not allowed"))
                break
            tokens.append(Token("name", name, col))
            i = m.end()
            continue
        op = next((o for o in _OPERATORS if text.startswith(o, i)), None)
        if op is not None:
            tokens.append(Token("op", op, col))
            i += len(op)
            continue
        tokens.append(Token("bad", ch, col, why=_WHY.get(ch) or _why_character(ch)))
        break
    else:
        tokens.append(Token("end", "", n + 1))
    return tokens


def _why_character(ch: str) -> str:
    """Why a character outside the language is refused; digits that are not 0-9 say so."""
    name = unicodedata.name(ch, "")
    if "SUPERSCRIPT" in name and unicodedata.digit(ch, None) is not None:
        power = unicodedata.digit(ch)
        return f"superscript {ch!r} is not allowed: write powers with '^' (x^{power}, not x{ch})"
    if unicodedata.numeric(ch, None) is not None:
        return f"{ch!r} ({name or 'a digit'}) is not a number here: only the ASCII digits 0-9 are"
    return f"character {ch!r} is not allowed"
