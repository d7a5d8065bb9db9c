"""Errors and warnings shared by every layer.

Ops raise these and never print; the CLI turns them into `meshtool: error: ...` and an exit code.

    InputError   bad input data (parse error, index out of range, non-manifold input, bad expression)
                 -> exit 3; carries an optional source (file name) and line number for the message
    OutputError  an output that cannot be written (a directory, read-only, disk full, closed
                 stdout) -> exit 3; names the path the user gave (never a temporary file)
    UsageError   a bad option value given to an op (a negative tolerance, an unknown name) -> exit 2,
                 like click's own usage errors; also a ValueError for Python callers
    MeshtoolWarning  something the user should hear about (unknown statements, dropped faces); ops
                 emit it with `warn(...)`, the CLI prints it to stderr unless -q
"""

from __future__ import annotations

import warnings


class MeshtoolError(Exception):
    """Base class of every error meshtool raises on purpose."""

    exit_code = 3


class InputError(MeshtoolError):
    """Bad input data. `str()` gives `source:line: message` when those are known."""

    exit_code = 3

    def __init__(self, message: str, source: str | None = None, line: int | None = None):
        self.message = message
        self.source = source
        self.line = line
        super().__init__(self.format())

    def format(self) -> str:
        where = ""
        if self.source is not None:
            where = f"{self.source}:"
            if self.line is not None:
                where += f"{self.line}:"
            where += " "
        return where + self.message

    def located(self, source: str) -> InputError:
        """The same error naming `source` (used when the reader did not know the file name)."""
        return InputError(self.message, source, self.line)

    def __str__(self) -> str:
        return self.format()


class OutputError(MeshtoolError, OSError):
    """An output that cannot be written. `str()` gives `path: message`; also an OSError (with
    errno when the system gave one) so that `except OSError` around a write catches it."""

    exit_code = 3

    def __init__(self, message: str, path: str, errno: int | None = None):
        super().__init__(f"{path}: {message}")
        self.message = message
        self.path = path
        self.errno = errno
        self.strerror = message
        self.filename = path

    def __str__(self) -> str:
        return f"{self.path}: {self.message}"


class UsageError(MeshtoolError, ValueError):
    """A bad option value (exit 2): ops raise it where the CLI's own option checks cannot reach."""

    exit_code = 2


class LossError(MeshtoolError):
    """A write asked to fail on loss (fail_on_loss, --fail-on-loss) and the output format cannot
    hold all of the mesh: exit 1, nothing written."""

    exit_code = 1


class MeshtoolWarning(UserWarning):
    """A warning meant for the user of the command line (printed as `meshtool: warning: ...`)."""


def warn(message: str) -> None:
    """Emit a user-facing warning; the CLI prints it to stderr (or drops it under -q)."""
    warnings.warn(message, MeshtoolWarning, stacklevel=2)
