"""Output safety: meshtool never damages what -o / --plot / stdout names (meshtool.output).

Every path is inside tmp_path: the devices are made here with os.mknod (a null device is (1, 3),
a full device (1, 7)); nothing touches /dev. Command-line tests run real subprocesses.
"""

import io
import os
import signal
import stat
import subprocess
import sys
import textwrap
import threading
from pathlib import Path

import click
import numpy as np
import pytest
from conftest import DATA, run_meshtool

import meshtool
from meshtool.cli.common import check_extra_output
from meshtool.errors import OutputError
from meshtool.output import open_output, same_path, write_bytes

CUBE = DATA / "cube.obj"
CUBE_OBJ = meshtool.format_obj(meshtool.read_obj(CUBE))   # what `meshtool convert cube.obj` writes
ROOT_ONLY = pytest.mark.skipif(os.geteuid() != 0, reason="os.mknod of a character device needs root")


def _meshtool_cmd():
    exe = Path(sys.executable).with_name("meshtool")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "meshtool"]


def _leftovers(directory) -> list[str]:
    return sorted(p.name for p in Path(directory).iterdir() if p.name.startswith(".meshtool-"))


def _char_device(path, minor: int) -> Path:
    os.mknod(path, 0o666 | stat.S_IFCHR, os.makedev(1, minor))
    return Path(path)


def _is_char_device(path, minor: int) -> bool:
    st = os.lstat(path)
    return stat.S_ISCHR(st.st_mode) and st.st_rdev == os.makedev(1, minor)


class _FifoReader:
    """Reads a FIFO whole in a thread; unblocks itself if nobody ever opens the writing end."""

    def __init__(self, path):
        self.path, self.data = path, None
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self):
        with open(self.path, "rb") as fh:
            self.data = fh.read()

    def finish(self):
        if self.thread.is_alive():
            try:   # the command never opened it: open the writing end so the reader sees EOF
                os.close(os.open(self.path, os.O_WRONLY | os.O_NONBLOCK))
            except OSError:
                pass
        self.thread.join(10)
        return self.data


def _grid_obj(tmp_path, n=120) -> Path:
    """An n x n grid of triangles (~1 MB of OBJ text), bigger than a pipe's buffer."""
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    positions = np.column_stack([x.ravel(), y.ravel(), np.sin(x.ravel()) * 0.1])
    i = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()
    faces = np.concatenate([np.column_stack([i, i + n + 1, i + 1]),
                            np.column_stack([i + 1, i + n + 1, i + n + 2])])
    path = tmp_path / "grid.obj"
    meshtool.write_obj(meshtool.Mesh.from_triangles(positions, faces), path)
    return path


# ------------------------------------------------------------------------- -o onto special files
def test_output_onto_fifo_writes_into_it(tmp_path):
    fifo = tmp_path / "pipe.obj"
    os.mkfifo(fifo)
    reader = _FifoReader(fifo)
    code, out, err = run_meshtool("convert", CUBE, "-o", fifo)
    assert reader.finish() == CUBE_OBJ
    assert (code, out, err) == (0, b"", "")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)
    assert _leftovers(tmp_path) == []


@ROOT_ONLY
def test_output_onto_null_device_keeps_the_device(tmp_path):
    null = _char_device(tmp_path / "null", 3)
    code, out, err = run_meshtool("convert", CUBE, "-o", null)
    assert (code, out, err) == (0, b"", "")
    assert _is_char_device(null, 3)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["null"]


@ROOT_ONLY
def test_output_onto_full_device_names_the_path_given(tmp_path):
    full = _char_device(tmp_path / "full", 7)
    code, out, err = run_meshtool("convert", CUBE, "-o", full)
    assert code == 3 and out == b""
    assert err == f"meshtool: error: {full}: No space left on device\n"
    assert _is_char_device(full, 7)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["full"]


@ROOT_ONLY
def test_stdout_on_a_full_device_names_stdout(tmp_path):
    full = _char_device(tmp_path / "full", 7)
    with open(full, "wb") as stdout:
        proc = subprocess.run(_meshtool_cmd() + ["convert", str(CUBE)], stdout=stdout,
                              stderr=subprocess.PIPE)
    assert proc.returncode == 3
    assert proc.stderr.decode() == "meshtool: error: <stdout>: No space left on device\n"
    assert _is_char_device(full, 7)


def test_output_onto_symlink_replaces_the_target_and_keeps_the_link(tmp_path):
    target = tmp_path / "target.obj"
    target.write_bytes(b"old\n")
    os.chmod(target, 0o640)
    link = tmp_path / "link.obj"
    link.symlink_to("target.obj")
    chain = tmp_path / "chain.obj"
    chain.symlink_to("link.obj")
    for name in (link, chain):
        target.write_bytes(b"old\n")
        code, out, err = run_meshtool("convert", CUBE, "-o", name)
        assert (code, out, err) == (0, b"", "")
        assert link.is_symlink() and os.readlink(link) == "target.obj"
        assert chain.is_symlink() and os.readlink(chain) == "link.obj"
        assert target.read_bytes() == CUBE_OBJ and not target.is_symlink()
        assert stat.S_IMODE(os.stat(target).st_mode) == 0o640
    assert _leftovers(tmp_path) == []


def test_output_onto_dangling_symlink_creates_its_target(tmp_path):
    (tmp_path / "sub").mkdir()
    link = tmp_path / "link.obj"
    link.symlink_to("sub/new.obj")
    code, _, err = run_meshtool("convert", CUBE, "-o", link)
    assert (code, err) == (0, "")
    assert link.is_symlink() and (tmp_path / "sub" / "new.obj").read_bytes() == CUBE_OBJ
    assert _leftovers(tmp_path) == [] and _leftovers(tmp_path / "sub") == []


def test_output_onto_directory_is_refused(tmp_path):
    directory = tmp_path / "out"
    directory.mkdir()
    code, out, err = run_meshtool("convert", CUBE, "-o", directory)
    assert (code, out) == (3, b"")
    assert err == f"meshtool: error: {directory}: is a directory\n"
    assert list(directory.iterdir()) == [] and _leftovers(tmp_path) == []


def test_read_only_output_is_refused_even_as_root(tmp_path):
    out = tmp_path / "out.obj"
    out.write_bytes(b"keep me\n")
    os.chmod(out, 0o444)
    before = os.stat(out)
    code, _, err = run_meshtool("convert", CUBE, "-o", out)
    assert code == 3
    assert err == f"meshtool: error: {out}: permission denied (the file is read-only)\n"
    after = os.stat(out)
    assert out.read_bytes() == b"keep me\n"
    assert (after.st_ino, after.st_mtime_ns, after.st_mode) == (before.st_ino, before.st_mtime_ns,
                                                                 before.st_mode)
    assert _leftovers(tmp_path) == []


def test_output_in_a_missing_directory_names_the_path(tmp_path):
    out = tmp_path / "nowhere" / "out.obj"
    code, _, err = run_meshtool("convert", CUBE, "-o", out)
    assert code == 3
    assert err == f"meshtool: error: {out}: No such file or directory\n"


def test_empty_output_name_is_a_usage_error(tmp_path):
    code, out, err = run_meshtool("convert", CUBE, "-o", "")
    assert (code, out) == (2, b"")
    assert "Invalid value for '-o' / '--output': an empty file name (use '-' for standard output)" in err


# ---------------------------------------------------------------------------------- extra outputs
def test_plot_may_not_be_the_input(tmp_path):
    src = tmp_path / "in.obj"
    src.write_bytes(CUBE.read_bytes())
    alias = tmp_path / "alias.png"
    alias.symlink_to("in.obj")
    for plot in (src, alias, tmp_path / "sub" / ".." / "in.obj"):
        code, out, err = run_meshtool("uv-check", src, "--plot", plot)
        assert (code, out) == (2, b"")
        assert f"Invalid value for '--plot': {plot} is the input {src}: it would be overwritten" in err
    assert src.read_bytes() == CUBE.read_bytes() and alias.is_symlink()


def test_plot_needs_the_png_extension(tmp_path):
    for plot in ("layout.jpg", "layout"):
        code, out, err = run_meshtool("uv-check", CUBE, "--plot", tmp_path / plot)
        assert (code, out) == (2, b"")
        assert (f"Invalid value for '--plot': {tmp_path / plot}: must end in .png "
                "(the file written is PNG)") in err
    assert list(tmp_path.iterdir()) == []
    code, _, err = run_meshtool("uv-check", CUBE, "--plot", tmp_path / "layout.PNG")
    assert (code, err) == (0, "") and (tmp_path / "layout.PNG").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_extra_output_check_knows_the_output_file(tmp_path):
    """The one helper every extra output (--plot, a future --heatmap) calls: -o is refused too,
    also when neither file exists yet."""
    out = tmp_path / "result.png"
    spelled_otherwise = str(tmp_path / "sub" / ".." / "result.png")
    with pytest.raises(click.BadParameter) as info:
        check_extra_output(spelled_otherwise, "--heatmap", ".png", inputs=["a.obj"], output=str(out))
    assert info.value.exit_code == 2
    assert info.value.format_message() == (f"Invalid value for '--heatmap': {spelled_otherwise} is the "
                                           f"output file (-o {out})")
    check_extra_output(str(tmp_path / "other.png"), "--heatmap", ".png", inputs=["-"], output="-")
    with pytest.raises(click.BadParameter, match="cannot be standard output"):
        check_extra_output("-", "--plot", ".png")


# ----------------------------------------------------------------------------------------- stdout
def test_closed_stdout_is_an_error_naming_stdout():
    for args in (["convert", str(CUBE)], ["info", str(CUBE)]):
        proc = subprocess.run(_meshtool_cmd() + args, stdin=subprocess.DEVNULL, stderr=subprocess.PIPE,
                              preexec_fn=lambda: os.close(1))
        assert proc.returncode == 3, args
        assert proc.stderr.decode() == "meshtool: error: <stdout>: standard output is closed\n"


def test_unwritable_stdout_names_stdout(tmp_path):
    readonly = tmp_path / "readonly"
    readonly.write_bytes(b"")
    with open(readonly, "rb") as stdout:
        proc = subprocess.run(_meshtool_cmd() + ["convert", str(CUBE)], stdout=stdout,
                              stderr=subprocess.PIPE)
    assert proc.returncode == 3
    assert proc.stderr.decode() == "meshtool: error: <stdout>: Bad file descriptor\n"
    assert readonly.read_bytes() == b""


def test_reader_going_away_is_not_an_error(tmp_path):
    grid = _grid_obj(tmp_path)
    proc = subprocess.Popen(_meshtool_cmd() + ["convert", str(grid)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    assert proc.stdout.read(100).startswith(b"v 0 0 0\n")
    proc.stdout.close()   # `| head`
    assert proc.wait(60) == 0
    assert proc.stderr.read() == b""


# ---------------------------------------------------------------------------- signals mid-write
SLOW_WRITE = textwrap.dedent("""
    import sys, time
    import meshtool.output as output
    real = output.OutputFile.write

    def slow(self, data):
        view = memoryview(data)
        real(self, view[: len(view) // 2])
        self.flush()
        sys.stderr.write("half written\\n")
        sys.stderr.flush()
        time.sleep(60)
        return real(self, view[len(view) // 2:])

    output.OutputFile.write = slow
    from meshtool.cli import main
    main(sys.argv[1:], prog_name="meshtool")
""")


def _default_signals():
    """In the child before exec: the three signals at their defaults, whatever this run inherited
    (under nohup SIGHUP is ignored, in a shell's background job SIGINT: meshtool rightly leaves an
    ignored signal ignored, and the signal sent below would then do nothing)."""
    for signum in (signal.SIGTERM, signal.SIGHUP, signal.SIGINT):
        signal.signal(signum, signal.SIG_DFL)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT])
def test_signal_mid_write_removes_the_temporary_file(tmp_path, signum):
    out = tmp_path / "out.obj"
    out.write_bytes(b"the old output\n")
    before = os.stat(out)
    proc = subprocess.Popen([sys.executable, "-c", SLOW_WRITE, "convert", str(CUBE), "-o", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=_default_signals)
    try:
        assert proc.stderr.readline() == b"half written\n"
        [tmp] = _leftovers(tmp_path)
        assert tmp.endswith(".tmp") and (tmp_path / tmp).stat().st_size == len(CUBE_OBJ) // 2
        proc.send_signal(signum)
        code = proc.wait(60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert code == 128 + signum
    expected = "interrupted" if signum == signal.SIGINT else f"terminated by {signal.Signals(signum).name}"
    assert proc.stderr.read().decode() == f"meshtool: error: {expected}\n"
    assert _leftovers(tmp_path) == []
    after = os.stat(out)
    assert out.read_bytes() == b"the old output\n"
    assert (after.st_ino, after.st_mtime_ns) == (before.st_ino, before.st_mtime_ns)


# ---------------------------------------------------------------------- inputs: exit 3, not 2
def _input_cases(bad):
    return [
        ["info", bad], ["convert", bad], ["transform", bad, "--translate", "1,0,0"], ["normals", bad],
        ["triangulate", bad], ["uv-check", bad], ["csg", "union", bad, str(CUBE)], ["contour", bad],
    ]


@pytest.mark.parametrize("kind", ["directory", "missing"])
def test_bad_input_path_is_exit_3_for_every_command(tmp_path, kind):
    bad = tmp_path / ("a_dir" if kind == "directory" else "missing.obj")
    if kind == "directory":
        bad.mkdir()
    message = "is a directory" if kind == "directory" else "no such file"
    for args in _input_cases(str(bad)):
        code, out, err = run_meshtool(*args, "-q")
        assert (code, out, err) == (3, b"", f"meshtool: error: {bad}: {message}\n"), args


def test_info_reports_the_readable_inputs_and_exits_3(tmp_path):
    missing = tmp_path / "missing.obj"
    mixed = DATA / "mixed.obj"
    code, out, err = run_meshtool("info", CUBE, missing, mixed)
    assert code == 3
    assert err == f"meshtool: error: {missing}: no such file\n"
    blocks = out.decode().split("\n\n")
    assert [b.splitlines()[0] for b in blocks] == [str(CUBE), str(mixed)]
    assert "positions 8, texcoords 18, normals 6" in blocks[0]
    assert "positions 18, texcoords 12, normals 1" in blocks[1]
    code, out, err = run_meshtool("info", CUBE, missing, mixed, "--json")
    import json

    reports = json.loads(out)
    assert code == 3 and [r["path"] for r in reports] == [str(CUBE), str(missing), str(mixed)]
    assert reports[1] == {"path": str(missing), "error": f"{missing}: no such file"}
    assert (reports[0]["positions"], reports[2]["positions"]) == (8, 18)


# ------------------------------------------------------------------------- the output module
def test_new_file_gets_umask_mode_and_replaced_file_keeps_its_mode(tmp_path):
    new = tmp_path / "new.obj"
    umask = os.umask(0o027)
    try:
        write_bytes(b"abc", new)
    finally:
        os.umask(umask)
    assert new.read_bytes() == b"abc" and stat.S_IMODE(os.stat(new).st_mode) == 0o640
    os.chmod(new, 0o604)
    write_bytes(b"defg", str(new))
    assert new.read_bytes() == b"defg" and stat.S_IMODE(os.stat(new).st_mode) == 0o604
    assert _leftovers(tmp_path) == []


def test_chunks_commit_only_when_the_body_succeeds(tmp_path):
    out = tmp_path / "out.obj"
    out.write_bytes(b"old")
    with open_output(out) as fh:
        assert fh.name == str(out)
        for chunk in (b"v 0 0 0\n", memoryview(b"v 1 0 0\n"), bytearray(b"v 0 1 0\n")):
            fh.write(chunk)
        assert out.read_bytes() == b"old" and len(_leftovers(tmp_path)) == 1
    assert fh.bytes_written == 24
    assert out.read_bytes() == b"v 0 0 0\nv 1 0 0\nv 0 1 0\n" and _leftovers(tmp_path) == []


@pytest.mark.parametrize("error", [ValueError("bad mesh"), KeyboardInterrupt()])
def test_failure_in_the_body_removes_the_temporary_file(tmp_path, error):
    out = tmp_path / "out.obj"
    out.write_bytes(b"old")
    with pytest.raises(type(error)) as info:
        with open_output(out) as fh:
            fh.write(b"partial")
            raise error
    assert info.value is error   # passed through unchanged
    assert out.read_bytes() == b"old" and _leftovers(tmp_path) == []
    with pytest.raises(ValueError):
        with open_output(tmp_path / "never.obj") as fh:
            raise ValueError("x")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.obj"]


def test_refusals_are_output_errors_naming_the_path(tmp_path):
    (tmp_path / "d").mkdir()
    with pytest.raises(OutputError) as info:
        write_bytes(b"x", tmp_path / "d")
    assert str(info.value) == f"{tmp_path / 'd'}: is a directory" and info.value.exit_code == 3
    assert isinstance(info.value, OSError)
    ro = tmp_path / "ro.obj"
    ro.write_bytes(b"keep")
    os.chmod(ro, 0o444)
    with pytest.raises(OutputError, match=r"ro.obj: permission denied \(the file is read-only\)$"):
        write_bytes(b"x", ro)
    assert ro.read_bytes() == b"keep"
    with pytest.raises(ValueError, match="cannot be empty"):
        write_bytes(b"x", "")
    missing = tmp_path / "no" / "x.obj"
    with pytest.raises(OutputError) as info:
        write_bytes(b"x", missing)
    assert str(info.value) == f"{missing}: No such file or directory" and ".meshtool" not in str(info.value)


def test_symlinks_fifo_and_devices_in_process(tmp_path):
    target = tmp_path / "t.obj"
    (tmp_path / "l1").symlink_to("t.obj")
    (tmp_path / "l2").symlink_to("l1")
    write_bytes(b"through two links", tmp_path / "l2")
    assert target.read_bytes() == b"through two links" and os.readlink(tmp_path / "l2") == "l1"
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    reader = _FifoReader(fifo)
    write_bytes(b"into the fifo", fifo)
    assert reader.finish() == b"into the fifo" and stat.S_ISFIFO(os.lstat(fifo).st_mode)
    if os.geteuid() == 0:
        null = _char_device(tmp_path / "null", 3)
        write_bytes(b"gone", null)
        assert _is_char_device(null, 3)
        full = _char_device(tmp_path / "full", 7)
        with pytest.raises(OutputError) as info:
            write_bytes(b"x" * 10000, full)
        assert str(info.value) == f"{full}: No space left on device" and info.value.errno == 28
        assert _is_char_device(full, 7)
    assert _leftovers(tmp_path) == []


def test_stdout_target(monkeypatch):
    buffer = io.BytesIO()
    text = io.TextIOWrapper(buffer, encoding="utf-8")
    monkeypatch.setattr(sys, "stdout", text)
    text.write("before ")   # pending text comes out first
    write_bytes(b"bytes", "-")
    with open_output(None) as fh:
        fh.write(b"!")
    assert buffer.getvalue() == b"before bytes!"
    monkeypatch.setattr(sys, "stdout", None)
    with pytest.raises(OutputError, match=r"^<stdout>: standard output is closed$"):
        write_bytes(b"x", "-")

    class Gone(io.RawIOBase):
        def writable(self):
            return True

        def write(self, data):
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(sys, "stdout", io.TextIOWrapper(io.BufferedWriter(Gone(), 4)))
    with pytest.raises(BrokenPipeError):   # the CLI turns this into a quiet exit 0
        write_bytes(b"x" * 100, "-")
    monkeypatch.setattr(sys, "stdout", io.StringIO())   # restore something harmless for teardown


def test_same_path(tmp_path):
    a = tmp_path / "a.obj"
    a.write_bytes(b"")
    (tmp_path / "link").symlink_to("a.obj")
    assert same_path(a, tmp_path / "link")
    assert same_path(tmp_path / "new.png", tmp_path / "x" / ".." / "new.png")
    assert not same_path(a, tmp_path / "b.obj")
    assert not same_path("-", "-") and not same_path(None, a)
