"""Every file meshtool writes goes through here: atomic where it can be, never harmful where not.

    with open_output(path) as fh:      fh.write(chunk) as often as needed; committed on success
        fh.write(data)
    write_bytes(data, path)            the same for one blob
    open_log(path, append)             a text file written as a run goes (batch --report), not atomic
    display_name(path) -> str          the name errors use: the path as given, '<stdout>' for '-'
    same_path(a, b) -> bool            do two paths (existing or not) name the same file?
    swap_in(tmp, target, st, fd) -> bool   how a big file replaces a big one (below)
    swap_libc()                        the libc swap_in calls (renameat2, sync_file_range), or None;
                                       the tests replace it with one that fails or races

What a path is decides how it is written:
- '-' or None: standard output. A closed or unwritable stdout is an OutputError naming
  '<stdout>'; a reader that went away (EPIPE) raises BrokenPipeError, for the CLI to treat as
  "done" (`meshtool ... | head`).
- a regular file or a new path: a temporary `.meshtool-*.tmp` beside it, renamed into place only
  when the `with` body finished; on any failure (an exception, KeyboardInterrupt, or a signal the
  CLI turned into an exception) the temporary file is removed and the old file is untouched. The
  new file gets the mode (and, where permitted, the owner) of the file it replaces; a new file
  0666 minus the umask.
- a symlink (also a chain of them): followed; its final target is replaced as above and the link
  stays a link. A dangling link creates its target.
- a character or block device, FIFO or socket: opened and written directly, never renamed over
  (renaming over /dev/null as root would replace the machine's /dev/null).
- a directory: refused ("is a directory"). An existing file without write permission is refused
  as `cp` would, and also when it has no write bit at all (root passes os.access() for anything).

Errors are OutputError (exit 3) naming the path the caller gave, never the temporary file.
Whether a path may be written at all (not an input, not another output of the command) is
meshtool.output_plan's decision: while a command runs, its check (WRITE_GUARD) is asked first.
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import os
import stat
import sys

from .errors import OutputError

STDOUT_NAME = "<stdout>"
TEMP_PREFIX = ".meshtool-"
TEMP_SUFFIX = ".tmp"
# Who may be written: a check that open_output calls with the path first, set by
# meshtool.output_plan.guarded() while a command runs (every path it writes was declared)
WRITE_GUARD: contextvars.ContextVar = contextvars.ContextVar("meshtool_write_guard", default=None)


def is_stdout(path) -> bool:
    return path is None or (isinstance(path, str) and path == "-")


def display_name(path) -> str:
    """The name a message uses for `path`: '<stdout>' for '-'/None, else the path as given."""
    return STDOUT_NAME if is_stdout(path) else os.fspath(path)


class OutputFile:
    """The binary file a `with open_output(...)` body writes to.

    write(data) takes bytes-like objects (any number of chunks, for streaming writers); errors
    are OutputError naming `name`, the path the caller gave. The temporary file of an atomic
    write also has rewind(): forget everything written so far (a writer that must start over)."""

    def __init__(self, raw, name: str, stdout: bool = False, rewindable: bool = False):
        self._raw = raw
        self.name = name
        self._stdout = stdout
        self.bytes_written = 0
        self.rewindable = rewindable

    def write(self, data) -> int:
        try:
            n = self._raw.write(data)
        except OSError as exc:
            raise self._error(exc) from None
        size = memoryview(data).nbytes
        self.bytes_written += size
        return size if n is None else n

    def flush(self) -> None:
        try:
            self._raw.flush()
        except OSError as exc:
            raise self._error(exc) from None

    def rewind(self) -> None:
        """Truncate the (temporary) file to nothing and write from its start again."""
        if not self.rewindable:
            raise ValueError(f"{self.name}: cannot rewind a stream")
        try:
            self._raw.flush()
            self._raw.seek(0)
            self._raw.truncate()
        except OSError as exc:
            raise self._error(exc) from None
        self.bytes_written = 0

    def _error(self, exc: OSError) -> BaseException:
        if self._stdout and isinstance(exc, BrokenPipeError):
            return exc  # the reader went away: the CLI's business, not an error of ours
        return _os_error(self.name, exc)


@contextlib.contextmanager
def open_output(path):
    """A binary OutputFile for `path` ('-' or None: stdout), committed when the body succeeds.

    See the module docstring for what each kind of path gets. Nothing is created or truncated
    before the body runs except the hidden temporary file (regular files) or the opened device."""
    guard = WRITE_GUARD.get()
    if guard is not None:
        guard(path)
    if is_stdout(path):
        with _open_stdout() as fh:
            yield fh
        return
    name = os.fspath(path)
    if not name:
        raise ValueError("an output path cannot be empty ('-' is standard output)")
    target = os.path.realpath(name) if os.path.islink(name) else name
    try:
        st = os.stat(target)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise _os_error(name, exc) from None
    if st is not None and stat.S_ISDIR(st.st_mode):
        raise OutputError("is a directory", name)
    if st is not None:
        _check_writable(name, target, st)
    opener = _open_atomic if st is None or stat.S_ISREG(st.st_mode) else _open_direct
    with opener(name, target, st) as fh:
        yield fh


def write_bytes(data, path) -> None:
    """Write `data` whole to `path` ('-' or None: stdout), as open_output does."""
    with open_output(path) as fh:
        fh.write(data)


def open_log(path, append: bool = False):
    """A text file written line by line as a run goes (batch's --report: what finished survives
    a kill, which is what --resume reads), so not atomic by design; but, as every output, only a
    path the running command declared (WRITE_GUARD), and errors name it (OutputError)."""
    guard = WRITE_GUARD.get()
    if guard is not None:
        guard(path)
    name = os.fspath(path)
    try:
        return open(name, "a" if append else "w", encoding="utf-8")   # noqa: SIM115
    except OSError as exc:
        raise _os_error(name, exc) from None


def same_path(a, b) -> bool:
    """True when paths `a` and `b` name the same file: os.path.samefile when both exist, else
    their real paths (symlinks resolved as far as they go) compared, so a not-yet-existing path
    is recognised too. '-' (a standard stream) is never the same as anything."""
    if is_stdout(a) or is_stdout(b):
        return False
    a, b = os.fspath(a), os.fspath(b)
    try:
        return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.normcase(os.path.realpath(a)) == os.path.normcase(os.path.realpath(b))


# --------------------------------------------------------------------------------- the openers
@contextlib.contextmanager
def _open_stdout():
    stream = sys.stdout
    if stream is None:   # the process started with fd 1 closed (`>&-`)
        raise OutputError("standard output is closed", STDOUT_NAME)
    fh = OutputFile(_StdoutBinary(stream), STDOUT_NAME, stdout=True)
    yield fh
    fh.flush()


class _StdoutBinary:
    """sys.stdout's binary buffer, after whatever text was written to sys.stdout before."""

    def __init__(self, stream):
        self._stream = stream
        self._started = False

    def _buffer(self):
        if not self._started:
            self._stream.flush()
            self._started = True
        return getattr(self._stream, "buffer", self._stream)

    def write(self, data):
        return self._buffer().write(data)

    def flush(self):
        self._buffer().flush()


@contextlib.contextmanager
def _open_atomic(name: str, target: str, st):
    directory = os.path.dirname(os.path.abspath(target))
    made = []   # the temporary file's path, set before the file exists: whenever a signal (an
    #             exception) comes, from its creation on, the file is removed
    try:
        try:
            fd = _create_temporary(directory, made)
        except OSError as exc:
            made.clear()   # nothing was created
            if isinstance(exc, PermissionError):
                raise OutputError(f"permission denied (cannot create a file in {directory})", name) from None
            raise _os_error(name, exc) from None
        raw = os.fdopen(fd, "wb")
        fh = OutputFile(raw, name, rewindable=True)
        try:
            yield fh
            fh.flush()
            _commit(name, made[0], target, st, raw.fileno(), fh.bytes_written)
        finally:
            with contextlib.suppress(OSError):
                raw.close()
    except BaseException as exc:
        if made and not getattr(exc, "keep_temporary", False):
            with contextlib.suppress(OSError):
                os.unlink(made[0])   # the new file not yet renamed, or (after an exchange) the old one
        raise


def _create_temporary(directory: str, made: list) -> int:
    """Create a new `.meshtool-*.tmp` in directory (0600, as mkstemp makes it); its path is put
    into `made` before the file is created, so that a signal that interrupts this (tempfile.mkstemp
    returns the path only after the file exists) still has it removed."""
    flags = os.O_RDWR | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_NOFOLLOW", 0)
    for _ in range(100):
        made[:] = [os.path.join(directory, f"{TEMP_PREFIX}{os.urandom(6).hex()}{TEMP_SUFFIX}")]
        try:
            return os.open(made[0], flags, 0o600)
        except FileExistsError:
            made.clear()
    raise FileExistsError(errno.EEXIST, "no free temporary file name", directory)


def _commit(name: str, tmp: str, target: str, st, fd: int = -1, size: int = 0) -> None:
    """Give `tmp` the replaced file's mode (and owner, where we may), then rename it over target
    (swapped in, see swap_in, when it replaces a big file by a big one)."""
    try:
        if st is None:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o666 & ~umask)
        else:
            if hasattr(os, "chown") and (st.st_uid, st.st_gid) != _owner(tmp):
                with contextlib.suppress(OSError):   # only root may give a file away
                    os.chown(tmp, st.st_uid, st.st_gid)
            os.chmod(tmp, stat.S_IMODE(st.st_mode) & 0o777)
        if st is not None and min(st.st_size, size) >= SWAP_MIN_BYTES and fd >= 0 \
                and swap_in(tmp, target, st, fd):
            return
        os.replace(tmp, target)
    except OutputError:
        raise
    except OSError as exc:
        raise _os_error(name, exc) from None


# Replacing a file by rename(2) removes the old file inside the call. On ext4 (data=ordered,
# auto_da_alloc, the default) that rename first starts the writeback of the new file's data, and
# freeing the old file's blocks then waits for the journal, which waits for that data: ~25 ms of
# waiting (not CPU) to replace a 29 MB file, against ~10 ms to remove it alone. So a big file
# is swapped in instead (renameat2 RENAME_EXCHANGE: just as atomic, the old file then under the
# temporary name), the old file removed while nothing of the new one is in flight, and then the
# new file's writeback started (sync_file_range), as the rename would have (so that a crash soon
# after leaves the old or the new file, not an empty one).
SWAP_MIN_BYTES = 1 << 20
_LIBC = []


def swap_libc():
    """libc with renameat2 and sync_file_range (Linux), or None."""
    if not _LIBC:
        lib = None
        if sys.platform.startswith("linux"):
            try:
                import ctypes

                lib = ctypes.CDLL(None, use_errno=True)
                lib.renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                          ctypes.c_uint]
                lib.sync_file_range.argtypes = [ctypes.c_int, ctypes.c_int64, ctypes.c_int64, ctypes.c_uint]
            except (ImportError, OSError, AttributeError):
                lib = None
        _LIBC.append(lib)
    return _LIBC[0]


def swap_in(tmp: str, target: str, st, fd: int) -> bool:
    """Exchange tmp and target, remove the old file (now named tmp), start the new one's writeback:
    True when done; False (nothing changed) where that cannot be done, and os.replace is used."""
    lib = swap_libc()
    if lib is None:
        return False
    at_fdcwd, exchange, write = -100, 2, 2   # AT_FDCWD, RENAME_EXCHANGE, SYNC_FILE_RANGE_WRITE
    try:
        now = os.lstat(target)
    except OSError:
        return False
    if not _same_file(now, st) or not stat.S_ISREG(now.st_mode):
        return False   # not the file checked in open_output any more: rename(2) decides
    if lib.renameat2(at_fdcwd, os.fsencode(tmp), at_fdcwd, os.fsencode(target), exchange) != 0:
        return False   # not Linux 3.15+, or a file system without it (EINVAL)
    old = os.lstat(tmp)
    if not _same_file(old, st):
        # replaced in between (after the lstat above): put that file back and let rename(2) decide.
        # Should even that fail, it stays under the temporary name: never remove a file that was
        # not the one checked (it could be anything, a device included)
        if lib.renameat2(at_fdcwd, os.fsencode(tmp), at_fdcwd, os.fsencode(target), exchange) == 0:
            return False
        error = OutputError(f"it was replaced while this command wrote it; the file found there is "
                            f"now {tmp}, the output is {target}", target)
        error.keep_temporary = True   # _open_atomic: not removed
        raise error
    os.unlink(tmp)
    lib.sync_file_range(fd, 0, 0, write)
    return True


def _same_file(a, b) -> bool:
    """Two stat results of one file, unchanged: the inode (which a file made after the other was
    removed may get again), its size and modification time."""
    return (a.st_dev, a.st_ino, a.st_size, a.st_mtime_ns) == (b.st_dev, b.st_ino, b.st_size, b.st_mtime_ns)


def _owner(path: str):
    st = os.stat(path)
    return st.st_uid, st.st_gid


@contextlib.contextmanager
def _open_direct(name: str, target: str, st):
    """A device, FIFO or socket: written in place. O_CREAT is left out so that a path that
    stopped existing since the stat is an error, not a new regular file written non-atomically."""
    try:
        fd = os.open(target, os.O_WRONLY | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise _os_error(name, exc) from None
    raw = os.fdopen(fd, "wb")
    try:
        opened = os.fstat(fd)
        if stat.S_ISREG(opened.st_mode) or stat.S_ISDIR(opened.st_mode):
            raise OutputError("changed while being opened (it is no longer a device or FIFO)", name)
        fh = OutputFile(raw, name)
        yield fh
        fh.flush()
    finally:
        with contextlib.suppress(OSError):
            raw.close()


def _check_writable(name: str, target: str, st) -> None:
    """Refuse what `cp` would refuse to overwrite, and (for root, whom os.access lets write
    anything) a file that has no write bit at all."""
    if not os.access(target, os.W_OK):
        raise OutputError("permission denied", name)
    if stat.S_IMODE(st.st_mode) & 0o222 == 0:
        raise OutputError("permission denied (the file is read-only)", name)


def _os_error(name: str, exc: OSError) -> OutputError:
    text = exc.strerror or errno.errorcode.get(exc.errno or 0) or str(exc)
    return OutputError(text, name, exc.errno)
