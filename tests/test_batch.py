"""meshtool batch: real worker processes (and a real dask LocalCluster); outputs byte-identical to
each command run alone; bad input, timeouts and killed workers reported per item; resume; JUnit."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ET
from pathlib import Path

from conftest import DATA, run_meshtool

MESHES = ["cube.obj", "mixed.obj", "sphere.obj"]


def _inputs(tmp_path, bad=True):
    src = tmp_path / "in"
    (src / "sub").mkdir(parents=True)
    shutil.copy(DATA / "cube.obj", src / "cube.obj")
    shutil.copy(DATA / "mixed.obj", src / "sub" / "mixed.obj")
    shutil.copy(DATA / "sphere.obj", src / "sphere.obj")
    if bad:
        (src / "sub" / "broken.obj").write_text("v 0 0 0\nf 1 2 3\n")
    return src


def _records(path):
    return {Path(r["path"]).name: r for r in map(json.loads, Path(path).read_text().splitlines())}


def test_outputs_reports_and_junit(tmp_path):
    src = _inputs(tmp_path)
    out, report, junit = tmp_path / "out", tmp_path / "r.jsonl", tmp_path / "j.xml"
    code, stdout, stderr = run_meshtool("batch", src, "--jobs", "2", "--out", f"{out}/{{relpath}}",
                                        "--report", report, "--junit", junit, "--progress", "none",
                                        "--", "normals", "--crease", "30")
    assert code == 3, stderr
    assert "batch: 3 ok, 0 check_failed, 1 bad_input, 0 timeout, 0 crashed" in stderr
    records = _records(report)
    assert {n: r["status"] for n, r in records.items()} == {
        "cube.obj": "ok", "sphere.obj": "ok", "mixed.obj": "ok", "broken.obj": "bad_input"}
    assert records["broken.obj"]["exit"] == 3
    assert records["broken.obj"]["error"] == \
        f"meshtool: error: {src}/sub/broken.obj:2: position index 2 out of range (file has 1 positions)"
    for rel in ["cube.obj", "sphere.obj", "sub/mixed.obj"]:
        alone = tmp_path / "alone.obj"
        summary = tmp_path / "alone.json"
        run_meshtool("normals", src / rel, "--crease", "30", "-o", alone, "--summary-json", summary,
                     check=True)
        assert (out / rel).read_bytes() == alone.read_bytes()
        assert records[Path(rel).name]["report"] == json.loads(summary.read_text())
    assert records["cube.obj"]["report"]["sharp_edges"] == 12
    assert not (out / "sub" / "broken.obj").exists()
    suite = ET.parse(junit).getroot().find("testsuite")
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("4", "0", "1")
    errors = [c.get("name") for c in suite.iter("testcase") if c.find("error") is not None]
    assert errors == [str(src / "sub" / "broken.obj")]


def test_check_failed_and_stdout_kept(tmp_path):
    report = tmp_path / "r.jsonl"
    code, _, stderr = run_meshtool("batch", DATA / "cube.obj", DATA / "sphere.obj", "--report", report,
                                   "--progress", "none", "--", "diff", "{path}", str(DATA / "cube.obj"),
                                   "--max-hausdorff", "1e-6", "--json")
    assert code == 1, stderr
    records = _records(report)
    assert records["cube.obj"]["status"] == "ok" and records["sphere.obj"]["status"] == "check_failed"
    assert json.loads(records["cube.obj"]["output"])["ok"] is True
    assert records["sphere.obj"]["report"]["ok"] is False


def _holder(fifo: Path) -> int:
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


def _gone(pid: int) -> None:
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


def _batch(*args):
    exe = Path(sys.executable).with_name("meshtool")
    return subprocess.Popen([str(exe), "batch", *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def check_timeout_reported(tmp_path, *options, wait=60):
    """A batch over a FIFO nobody writes (the reading command waits for ever: a real stalled input)
    and two meshes, with --timeout 0.5 and `options`: the stalled item times out, the rest finish."""
    fifo = tmp_path / "stalled.obj"
    os.mkfifo(fifo)
    report = tmp_path / "r.jsonl"
    proc = _batch(fifo, DATA / "cube.obj", DATA / "sphere.obj", *options, "--timeout", "0.5",
                  "--report", report, "--progress", "none", "--", "info", "--json")
    _, stderr = proc.communicate(timeout=wait)
    assert proc.returncode == 3, stderr
    records = _records(report)
    assert records["stalled.obj"]["status"] == "timeout"
    assert records["stalled.obj"]["error"] == "timed out after 0.5 s (worker killed)"
    assert records["cube.obj"]["status"] == records["sphere.obj"]["status"] == "ok"
    assert json.loads(records["cube.obj"]["output"])["faces"] == 6


def test_timeout_kills_the_worker_and_the_rest_finish(tmp_path):
    check_timeout_reported(tmp_path, "--jobs", "2")


def _parent(pid: int) -> int:
    return int(Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[1])


def _kill_reader(fifo, killed):
    with open(fifo, "wb"):   # returns when the worker opened the FIFO: it is mid-item now
        pid = _holder(fifo)
        os.kill(pid, signal.SIGKILL)
        killed.append(pid)


def kill_then_feed(fifo, killed):
    """_kill_reader, then (once the killed worker has let go of the FIFO) feed the FIFO a mesh:
    what the item's rerun on a fresh worker reads."""
    _kill_reader(fifo, killed)
    _gone(killed[0])   # else the next open pairs with the dying reader and the mesh is lost
    with open(fifo, "wb") as fh:
        fh.write((DATA / "cube.obj").read_bytes())


def test_worker_killed_mid_run_is_crashed_or_retried(tmp_path):
    fifo = tmp_path / "victim.obj"
    os.mkfifo(fifo)
    report = tmp_path / "r.jsonl"
    killed = []
    thread = threading.Thread(target=_kill_reader, args=(fifo, killed), daemon=True)
    thread.start()
    proc = _batch(DATA / "cube.obj", fifo, DATA / "sphere.obj", "--jobs", "1", "--report", report,
                  "--progress", "none", "--", "info", "--json")
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 4, stderr
    records = _records(report)
    assert records["victim.obj"]["status"] == "crashed"
    assert records["victim.obj"]["error"] == f"worker {killed[0]} killed by SIGKILL"
    assert records["cube.obj"]["status"] == records["sphere.obj"]["status"] == "ok"

    # with --retries 1 the item runs again on a fresh worker (which this time gets its mesh)
    killed.clear()
    threading.Thread(target=kill_then_feed, args=(fifo, killed), daemon=True).start()
    proc = _batch(fifo, "--retries", "1", "--report", report, "--progress", "none", "--", "info", "--json")
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert _records(report)["victim.obj"]["status"] == "ok"
    assert len(killed) == 1


def test_killed_batch_leaves_no_worker_behind(tmp_path):
    # a worker blocked in a stalled read would otherwise outlive a batch killed with SIGKILL
    fifo = tmp_path / "stalled.obj"
    os.mkfifo(fifo)
    proc = _batch(fifo, "--jobs", "1", "--progress", "none", "--", "info")
    with open(fifo, "wb"):   # returns when the worker opened the FIFO: it waits for our bytes now
        worker = _holder(fifo)
        assert _parent(worker) == proc.pid
        proc.kill()
        proc.communicate(timeout=60)
        _gone(worker)


def test_resume_skips_exactly_the_finished_items(tmp_path):
    src = _inputs(tmp_path)
    out, report = tmp_path / "out", tmp_path / "r.jsonl"
    args = ["batch", src, "--out", f"{out}/{{relpath}}", "--report", report, "--progress", "none"]
    assert run_meshtool(*args, "--", "triangulate")[0] == 3
    (out / "sphere.obj").unlink()            # as if the batch was killed before it got there
    code, _, stderr = run_meshtool(*args, "--resume", "--", "triangulate")
    assert code == 3, stderr
    assert "2 skipped (done before)" in stderr
    lines = [json.loads(line) for line in report.read_text().splitlines()]
    assert sorted(Path(r["path"]).name for r in lines[4:]) == ["broken.obj", "sphere.obj"]
    assert (out / "sphere.obj").exists()


def test_usage_errors(tmp_path):
    code, _, stderr = run_meshtool("batch", DATA / "cube.obj")
    assert code == 2 and "give the command to run after `--`" in stderr
    code, _, stderr = run_meshtool("batch", tmp_path / "nothing*.obj", "--", "info")
    assert code == 2 and "no input files" in stderr


def test_dask_local_cluster_with_memory_urls(tmp_path):
    import fsspec

    from meshtool.batch import run_batch

    fs = fsspec.filesystem("memory")
    for name in ["cube.obj", "mixed.obj"]:
        fs.pipe(f"/batch-test/in/{name}", (DATA / name).read_bytes())
    report = tmp_path / "r.jsonl"
    code = run_batch(["memory://batch-test/in/"], ["normals", "--crease", "30"],
                     out="memory://batch-test/out/{relpath}", jobs=2, scheduler="local",
                     report=str(report), progress="none")
    assert code == 0
    records = _records(report)
    assert {n: r["status"] for n, r in records.items()} == {"cube.obj": "ok", "mixed.obj": "ok"}
    for name in ["cube.obj", "mixed.obj"]:
        alone = tmp_path / name
        run_meshtool("normals", DATA / name, "--crease", "30", "-o", alone, check=True)
        assert fs.cat(f"/batch-test/out/{name}") == alone.read_bytes()
    fs.rm("/batch-test", recursive=True)
