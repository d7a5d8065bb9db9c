"""meshtool batch: real worker processes (and a real dask LocalCluster); outputs byte-identical to
each command run alone; bad input, timeouts and killed workers reported per item; resume; JUnit."""

from __future__ import annotations

import json
import os
import shutil
import threading
import xml.etree.ElementTree as ET
from pathlib import Path

from conftest import DATA, run_meshtool
from helpers_batch import (
    check_timeout_reported,
    fifo_holder,
    kill_reader,
    kill_then_feed,
    parent_pid,
    report_records,
    start_batch,
    wait_gone,
)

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



def test_outputs_reports_and_junit(tmp_path):
    src = _inputs(tmp_path)
    out, report, junit = tmp_path / "out", tmp_path / "r.jsonl", tmp_path / "j.xml"
    code, stdout, stderr = run_meshtool("batch", src, "--jobs", "2", "--out", f"{out}/{{relpath}}",
                                        "--report", report, "--junit", junit, "--progress", "none",
                                        "--", "normals", "--crease", "30")
    assert code == 3, stderr
    assert "batch: 3 ok, 0 check_failed, 1 bad_input, 0 timeout, 0 crashed" in stderr
    records = report_records(report)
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
    records = report_records(report)
    assert records["cube.obj"]["status"] == "ok" and records["sphere.obj"]["status"] == "check_failed"
    assert json.loads(records["cube.obj"]["output"])["ok"] is True
    assert records["sphere.obj"]["report"]["ok"] is False






def test_timeout_kills_the_worker_and_the_rest_finish(tmp_path):
    check_timeout_reported(tmp_path, "--jobs", "2")





def test_worker_killed_mid_run_is_crashed_or_retried(tmp_path):
    fifo = tmp_path / "victim.obj"
    os.mkfifo(fifo)
    report = tmp_path / "r.jsonl"
    killed = []
    thread = threading.Thread(target=kill_reader, args=(fifo, killed), daemon=True)
    thread.start()
    proc = start_batch(DATA / "cube.obj", fifo, DATA / "sphere.obj", "--jobs", "1", "--report", report,
                  "--progress", "none", "--", "info", "--json")
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 4, stderr
    records = report_records(report)
    assert records["victim.obj"]["status"] == "crashed"
    assert records["victim.obj"]["error"] == f"worker {killed[0]} killed by SIGKILL"
    assert records["cube.obj"]["status"] == records["sphere.obj"]["status"] == "ok"

    # with --retries 1 the item runs again on a fresh worker (which this time gets its mesh)
    killed.clear()
    threading.Thread(target=kill_then_feed, args=(fifo, killed), daemon=True).start()
    proc = start_batch(fifo, "--retries", "1", "--report", report, "--progress", "none", "--", "info",
                       "--json")
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert report_records(report)["victim.obj"]["status"] == "ok"
    assert len(killed) == 1


def test_killed_batch_leaves_no_worker_behind(tmp_path):
    # a worker blocked in a stalled read would otherwise outlive a batch killed with SIGKILL
    fifo = tmp_path / "stalled.obj"
    os.mkfifo(fifo)
    proc = start_batch(fifo, "--jobs", "1", "--progress", "none", "--", "info")
    with open(fifo, "wb"):   # returns when the worker opened the FIFO: it waits for our bytes now
        worker = fifo_holder(fifo)
        assert parent_pid(worker) == proc.pid
        proc.kill()
        proc.communicate(timeout=60)
        wait_gone(worker)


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
    records = report_records(report)
    assert {n: r["status"] for n, r in records.items()} == {"cube.obj": "ok", "mixed.obj": "ok"}
    for name in ["cube.obj", "mixed.obj"]:
        alone = tmp_path / name
        run_meshtool("normals", DATA / name, "--crease", "30", "-o", alone, check=True)
        assert fs.cat(f"/batch-test/out/{name}") == alone.read_bytes()
    fs.rm("/batch-test", recursive=True)
