"""A big file replaced by a big one is swapped in (renameat2 RENAME_EXCHANGE, the old file then
removed): as atomic as the rename, and the same result (content, mode, other hard links, no
temporary file left), and os.replace wherever the swap cannot be done or the target changed."""

import os
import stat

import pytest

from meshtool import output
from meshtool.errors import OutputError
from meshtool.output import open_output, write_bytes

BIG = output.SWAP_MIN_BYTES
needs_swap = pytest.mark.skipif(output.swap_libc() is None, reason="no renameat2 here (not Linux)")


def _leftovers(directory):
    return sorted(p.name for p in directory.iterdir() if p.name.startswith(output.TEMP_PREFIX))


def _no_replace(monkeypatch):
    def refuse(*args):
        raise AssertionError("os.replace was called: the file was not swapped in")

    monkeypatch.setattr(output.os, "replace", refuse)


@needs_swap
def test_big_file_is_swapped_in_keeping_mode_and_other_links(tmp_path, monkeypatch):
    out, other = tmp_path / "big.ply", tmp_path / "other-link.ply"
    old, new = b"o" * BIG, b"n" * (BIG + 5)
    out.write_bytes(old)
    os.chmod(out, 0o640)
    os.link(out, other)
    _no_replace(monkeypatch)
    write_bytes(new, out)
    assert out.read_bytes() == new and stat.S_IMODE(os.stat(out).st_mode) == 0o640
    assert other.read_bytes() == old and os.stat(other).st_nlink == 1   # the old file, one link left
    assert _leftovers(tmp_path) == []


def test_small_files_and_new_files_are_renamed(tmp_path):
    calls = []
    real = output.swap_in
    output.swap_in = lambda *a: calls.append(a) or real(*a)
    try:
        small = tmp_path / "small.ply"
        small.write_bytes(b"o" * BIG)
        write_bytes(b"n" * 10, small)              # the new file is small
        fresh = tmp_path / "fresh.ply"
        write_bytes(b"n" * BIG, fresh)             # nothing to replace
        tiny = tmp_path / "tiny.ply"
        tiny.write_bytes(b"o")
        write_bytes(b"n" * BIG, tiny)              # the old file is small
    finally:
        output.swap_in = real
    assert calls == []
    assert small.read_bytes() == b"n" * 10 and fresh.read_bytes() == tiny.read_bytes() == b"n" * BIG
    assert _leftovers(tmp_path) == []


class _NoExchange:
    """A libc whose renameat2 fails (an old kernel, a file system without RENAME_EXCHANGE)."""

    def renameat2(self, *args):
        return -1

    def sync_file_range(self, *args):
        raise AssertionError("not swapped: nothing to start")


def test_without_the_exchange_the_file_is_renamed(tmp_path, monkeypatch):
    out = tmp_path / "big.ply"
    out.write_bytes(b"o" * BIG)
    monkeypatch.setattr(output, "swap_libc", _NoExchange)
    write_bytes(b"n" * BIG, out)
    assert out.read_bytes() == b"n" * BIG and _leftovers(tmp_path) == []


@needs_swap
def test_target_replaced_during_the_write_is_renamed_over(tmp_path):
    out = tmp_path / "big.ply"
    out.write_bytes(b"o" * BIG)
    with open_output(out) as fh:
        fh.write(b"n" * BIG)
        os.unlink(out)
        out.write_bytes(b"r" * BIG)    # another file (another inode) under the name meanwhile
    assert out.read_bytes() == b"n" * BIG and _leftovers(tmp_path) == []


@needs_swap
def test_target_turned_directory_during_the_write_is_an_error_and_kept(tmp_path):
    out = tmp_path / "big.ply"
    out.write_bytes(b"o" * BIG)
    with pytest.raises(OutputError) as info:
        with open_output(out) as fh:
            fh.write(b"n" * BIG)
            os.unlink(out)
            out.mkdir()
            (out / "inside").write_bytes(b"x")
    assert info.value.args and str(out) in str(info.value)
    assert (out / "inside").read_bytes() == b"x" and _leftovers(tmp_path) == []


def test_rewind_starts_the_temporary_file_over_and_streams_cannot(tmp_path, capsysbinary):
    out = tmp_path / "out.ply"
    with open_output(out) as fh:
        fh.write(b"first attempt")
        assert fh.rewindable
        fh.rewind()
        fh.write(b"second")
        assert fh.bytes_written == 6
    assert out.read_bytes() == b"second"
    with open_output("-") as fh:
        assert not fh.rewindable
        with pytest.raises(ValueError, match="cannot rewind"):
            fh.rewind()


class _RacedExchange:
    """The real renameat2, but another process puts a new file (a device, say) under the target's
    name just before the first exchange; the exchange that would put it back fails when `back_fails`."""

    def __init__(self, target, back_fails):
        self.real, self.target, self.back_fails, self.calls = output.swap_libc(), target, back_fails, 0

    def renameat2(self, *args):
        self.calls += 1
        if self.calls == 1:
            os.unlink(self.target)
            self.target.write_bytes(b"foreign")
            return self.real.renameat2(*args)
        return -1 if self.back_fails else self.real.renameat2(*args)

    def sync_file_range(self, *args):
        raise AssertionError("the foreign file was taken for the old one")


@needs_swap
@pytest.mark.parametrize("back_fails", [False, True])
def test_a_file_put_there_during_the_swap_is_never_removed(tmp_path, monkeypatch, back_fails):
    out = tmp_path / "big.ply"
    out.write_bytes(b"o" * BIG)
    raced = _RacedExchange(out, back_fails)
    monkeypatch.setattr(output, "swap_libc", lambda: raced)
    if not back_fails:   # put back, then renamed over as rename(2) alone would have done
        write_bytes(b"n" * BIG, out)
        assert out.read_bytes() == b"n" * BIG and _leftovers(tmp_path) == []
        return
    with pytest.raises(OutputError, match="was replaced while this command wrote it"):
        write_bytes(b"n" * BIG, out)
    assert out.read_bytes() == b"n" * BIG   # the output is in place
    (kept,) = _leftovers(tmp_path)          # and the foreign file kept, under the temporary name
    assert (tmp_path / kept).read_bytes() == b"foreign"
