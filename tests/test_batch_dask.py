"""meshtool batch --scheduler: a real dask LocalCluster. Tasks of several items (chunks) give the same
report (one line per item) and outputs as the local pool; per-item timeouts, killed meshtool workers
(retried), --fail-fast, and a dask worker process lost mid-run (its chunk re-run)."""

from __future__ import annotations

import os
import shutil
import signal
import threading

from conftest import DATA
from helpers_batch import (
    check_timeout_reported,
    fifo_holder,
    kill_then_feed,
    parent_pid,
    report_records,
    start_batch,
    wait_gone,
)

from meshtool.batch import distributed as D


def test_chunk_size_grows_from_one_and_shrinks_at_the_end():
    assert D.chunk_size(1, None, 1000, 2) == 1            # no item's time known yet
    assert D.chunk_size(1, 0.001, 1000, 2) == 2           # at most twice the last
    assert D.chunk_size(32, 0.001, 1000, 2) == D.MAX_CHUNK
    assert D.chunk_size(8, 0.05, 1000, 2) == 4            # about CHUNK_SECONDS of work
    assert D.chunk_size(64, 0.001, 40, 2) == 5            # WINDOW tasks per thread for the 40 left
    assert D.chunk_size(64, 0.001, 3, 2) == 1
    assert D.chunk_size(1, 5.0, 1000, 2) == 1             # slow items: one a task


def _many(tmp_path, n):
    src = tmp_path / "in"
    src.mkdir()
    for i in range(n):
        shutil.copy(DATA / ("cube.obj" if i % 2 else "sphere.obj"), src / f"m{i:03d}.obj")
    (src / "m999_broken.obj").write_text("v 0 0 0\nf 1 2 3\n")
    return src


def test_chunks_give_the_pool_report_and_outputs(tmp_path, monkeypatch):
    from meshtool.batch import run_batch

    src = _many(tmp_path, 80)
    sizes = []
    chunk_size = D.chunk_size
    monkeypatch.setattr(D, "chunk_size", lambda *a: sizes.append(chunk_size(*a)) or sizes[-1])
    runs = {}
    for name, scheduler in [("pool", None), ("dask", "local")]:
        report = tmp_path / f"{name}.jsonl"
        runs[name] = run_batch([str(src)], ["normals", "--crease", "30"],
                               out=f"{tmp_path}/{name}/{{relpath}}", jobs=2, scheduler=scheduler,
                               report=str(report), progress="none",
                               show_summary=False)
        lines = report.read_text().splitlines()
        assert len(lines) == 81
    assert runs == {"pool": 3, "dask": 3}
    assert max(sizes) > 1   # items went several to a task
    pool, dask = report_records(tmp_path / "pool.jsonl"), report_records(tmp_path / "dask.jsonl")
    assert pool.keys() == dask.keys()
    for name, record in pool.items():
        other = dask[name]
        assert (other["status"], other["exit"], other["report"], other["error"]) == \
            (record["status"], record["exit"], record["report"], record["error"])
        assert other["command"] == record["command"].replace("/pool/", "/dask/")
    assert dask["m999_broken.obj"]["status"] == "bad_input"
    for i in range(80):
        name = f"m{i:03d}.obj"
        assert (tmp_path / "dask" / name).read_bytes() == (tmp_path / "pool" / name).read_bytes()


def test_timeout_and_killed_worker_on_dask(tmp_path):
    check_timeout_reported(tmp_path, "--scheduler", "local", "--jobs", "2", wait=120)

    victim, killed = tmp_path / "victim.obj", []
    os.mkfifo(victim)
    threading.Thread(target=kill_then_feed, args=(victim, killed), daemon=True).start()
    report2 = tmp_path / "r2.jsonl"
    proc = start_batch(DATA / "sphere.obj", victim, "--scheduler", "local", "--jobs", "1", "--retries", "1",
                  "--report", report2, "--progress", "none", "--", "info", "--json")
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    records = report_records(report2)
    assert records["victim.obj"]["status"] == records["sphere.obj"]["status"] == "ok"
    assert len(killed) == 1


def test_fail_fast_on_dask_starts_nothing_after_the_failure(tmp_path):
    from meshtool.batch import run_batch

    bad = tmp_path / "a_broken.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    report = tmp_path / "r.jsonl"
    code = run_batch([str(bad), *(str(DATA / n) for n in ["cube.obj", "mixed.obj", "sphere.obj"])],
                     ["info", "--json"], jobs=1, scheduler="local", fail_fast=True, report=str(report),
                     progress="none", show_summary=False)
    assert code == 3
    assert [r["status"] for r in report_records(report).values()] == ["bad_input"]


def test_dask_worker_lost_mid_run_has_its_chunk_rerun(tmp_path):
    from dask.distributed import LocalCluster

    from meshtool.batch import run_batch

    victim, killed = tmp_path / "victim.obj", []
    os.mkfifo(victim)

    def kill_dask_worker_then_feed():
        with open(victim, "wb"):
            holder = fifo_holder(victim)   # the meshtool worker; its parent is the dask worker process
            parent = parent_pid(holder)
            os.kill(parent, signal.SIGKILL)
            os.kill(holder, signal.SIGKILL)
            killed.append(parent)
        wait_gone(holder)   # else the next open pairs with the dying reader
        with open(victim, "wb") as fh:   # the chunk's rerun, on another dask worker, reads its mesh
            fh.write((DATA / "cube.obj").read_bytes())

    threading.Thread(target=kill_dask_worker_then_feed, daemon=True).start()
    report = tmp_path / "r.jsonl"
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      scheduler_kwargs={"dashboard_address": ":0"}) as cluster:
        code = run_batch([str(DATA / "sphere.obj"), str(victim), str(DATA / "mixed.obj")], ["info", "--json"],
                         jobs=2, scheduler=cluster.scheduler_address, report=str(report), progress="none",
                         show_summary=False)
    assert code == 0
    assert len(killed) == 1
    records = report_records(report)
    assert {n: r["status"] for n, r in records.items()} == \
        {"sphere.obj": "ok", "victim.obj": "ok", "mixed.obj": "ok"}
    assert len(report.read_text().splitlines()) == 3
