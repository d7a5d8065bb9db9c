"""Helpers the batch tests share (test_batch.py, test_batch_dask.py): starting `meshtool batch`,
reading its JSON-lines report, and finding, killing and waiting for the worker processes
(Linux /proc).

    report_records(path) -> {file name: record}    the report's lines by their input's name
    start_batch(*args) -> Popen                    `meshtool batch ARGS`, stdout/stderr piped (text)
    check_timeout_reported(tmp_path, *options)     a stalled FIFO item times out, the rest finish
    fifo_holder(fifo) -> pid                       the process (not this one) that has fifo open
    parent_pid(pid) -> pid                         its parent
    wait_gone(pid)                                 until every thread of pid has exited
    kill_reader(fifo, killed)                      open fifo, SIGKILL its reader, append its pid
    kill_then_feed(fifo, killed)                   kill_reader, then feed fifo a mesh (the rerun's)
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from conftest import DATA


def report_records(path):
    """{file name: record} of a batch report (JSON lines)."""
    return {Path(r["path"]).name: r for r in map(json.loads, Path(path).read_text().splitlines())}


def fifo_holder(fifo: Path) -> int:
    """The pid of the process that has `fifo` open (the worker reading it), other than this one
    (the test holds the writing end: killing the first holder found killed pytest itself)."""
    me = str(os.getpid())
    for pid in filter(lambda p: p.isdigit() and p != me, os.listdir("/proc")):
        try:
            for fd in os.listdir(f"/proc/{pid}/fd"):
                if os.readlink(f"/proc/{pid}/fd/{fd}") == str(fifo):
                    return int(pid)
        except OSError:
            continue
    raise AssertionError("nobody has the FIFO open")


def wait_gone(pid: int) -> None:
    """Wait until every thread of process pid has exited (zombie or reaped): only then are its files,
    the FIFO's reading end included, released. The main thread's own state is not enough: a worker
    has other threads, and the main thread shows Z while they still hold the shared file table (the
    next open of the FIFO would then pair with the dying reader and its bytes be lost). A thread
    that went while we looked (its stat file gone) has exited; the others are looked at again."""
    for _ in range(2000):
        try:
            tids = os.listdir(f"/proc/{pid}/task")
        except OSError:
            return   # reaped
        states = []
        for tid in tids:
            try:
                with open(f"/proc/{pid}/task/{tid}/stat") as fh:
                    states.append(fh.read().rsplit(")", 1)[1].split()[0])
            except OSError:
                continue   # that thread exited and was reaped
        if all(state in "ZX" for state in states):
            return
        time.sleep(0.01)
    raise AssertionError(f"process {pid} is still alive")


def start_batch(*args):
    """`meshtool batch ARGS` started (the installed console script), stdout and stderr piped."""
    exe = Path(sys.executable).with_name("meshtool")
    return subprocess.Popen([str(exe), "batch", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def check_timeout_reported(tmp_path, *options, wait=60):
    """A batch over a FIFO nobody writes (the reading command waits for ever: a real stalled input)
    and two meshes, with --timeout 0.5 and `options`: the stalled item times out, the rest finish."""
    fifo = tmp_path / "stalled.obj"
    os.mkfifo(fifo)
    report = tmp_path / "r.jsonl"
    proc = start_batch(fifo, DATA / "cube.obj", DATA / "sphere.obj", *options, "--timeout", "0.5",
                  "--report", report, "--progress", "none", "--", "info", "--json")
    _, stderr = proc.communicate(timeout=wait)
    assert proc.returncode == 3, stderr
    records = report_records(report)
    assert records["stalled.obj"]["status"] == "timeout"
    assert records["stalled.obj"]["error"] == "timed out after 0.5 s (worker killed)"
    assert records["cube.obj"]["status"] == records["sphere.obj"]["status"] == "ok"
    assert json.loads(records["cube.obj"]["output"])["faces"] == 6


def parent_pid(pid: int) -> int:
    """The parent of process pid (/proc/pid/stat)."""
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def kill_reader(fifo, killed):
    """Open `fifo` for writing (blocks until a worker reads it), SIGKILL that worker, note its pid."""
    with open(fifo, "wb"):   # returns when the worker opened the FIFO: it is mid-item now
        pid = fifo_holder(fifo)
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)


def kill_then_feed(fifo, killed):
    """kill_reader, then (once the killed worker has let go of the FIFO) feed the FIFO a mesh:
    what the item's rerun on a fresh worker reads."""
    kill_reader(fifo, killed)
    wait_gone(killed[0])   # else the next open pairs with the dying reader and the mesh is lost
    with open(fifo, "wb") as fh:
        fh.write((DATA / "cube.obj").read_bytes())
