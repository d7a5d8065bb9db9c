"""The same batch over a dask.distributed cluster: --scheduler tcp://host:8786, or `local`.

A task is a chunk of items: it runs them on its dask worker thread's own long-lived meshtool worker
process (pool.run_chunk: the next item waiting in the worker's pipe, the same timeout and crash
handling as the local pool), its URL inputs and outputs staged there (remote.py). A dask task
costs a few milliseconds of scheduler, worker and client time (all in this process with `local`),
more than a small item's own work, so chunks grow: the first tasks hold one item each, then each
new chunk holds up to twice the last, as many items as take about CHUNK_SECONDS by the times seen
so far, and no more than keeps WINDOW tasks per worker thread for the items left (the end of the
run balances, a lost worker re-runs a few items). A dask worker lost mid-run has its chunk re-run
by the scheduler. The report gets each item's line when its chunk returns. With --fail-fast every
task is one item and each worker thread has one at a time (nothing starts after a failure is seen).
`local` starts a LocalCluster of `jobs` single-threaded workers in this process (threads: each
drives a worker process, which does the work), whose worker processes start before dask is
imported.
"""

from __future__ import annotations

import contextlib
import uuid

import click

INSTALL_HINT = ("--scheduler needs dask.distributed: pip install 'dask[distributed]' fsspec "
                "(or `pip install meshtool[dask]`)")
WINDOW = 4           # tasks in flight per worker thread: a 10,000-item run holds a few futures, not all
CHUNK_SECONDS = 0.2  # the work of one task, by the items' times so far (a task costs a few ms)
MAX_CHUNK = 64


def _task(chunk, timeout, retries):
    from .pool import run_chunk
    from .remote import staged

    with contextlib.ExitStack() as stack:   # the outputs are uploaded when the chunk has run
        jobs = [{**job, "args": stack.enter_context(staged(job)), "path": None, "output": None}
                for job in chunk]
        return list(run_chunk(jobs, timeout, retries))


def chunk_size(last: int, item_seconds: float | None, left: int | None, threads: int) -> int:
    """Items in the next task: 1 until an item's time is known, then at most twice the last, about
    CHUNK_SECONDS of work, and at most left / (threads * WINDOW) (left: items not submitted)."""
    if item_seconds is None:
        return 1
    size = min(2 * last, MAX_CHUNK, int(CHUNK_SECONDS / max(item_seconds, 1e-6)))
    if left is not None:
        size = min(size, left // (threads * WINDOW))
    return max(1, size)


def _client(address: str, size: int):
    """(client, cluster or None)."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise click.UsageError(INSTALL_HINT) from None
    if address != "local":
        return Client(address, timeout="20s"), None
    # no dashboard; the scheduler's HTTP server (health, metrics) on a free port, not 8787: a second
    # batch, or anything else on 8787, would otherwise get a "Port 8787 is already in use" warning
    cluster = LocalCluster(n_workers=size, threads_per_worker=1, processes=False, dashboard_address=None,
                           scheduler_kwargs={"dashboard_address": ":0"})
    return Client(cluster), cluster


def run_dask(address: str, jobs, size: int, timeout: float | None, retries: int, stop,
             total: int | None = None, fail_fast: bool = False):
    """Yield each job's result as its chunk finishes; stop() -> True ends submitting. total: the
    number of jobs (it sizes the chunks of the end of the run)."""
    from . import pool

    if address == "local":
        pool.prestart(size)   # they import meshtool while dask is imported and the cluster starts
    try:
        client, cluster = _client(address, size)
    except BaseException:
        pool.close_thread_workers()
        raise
    try:
        yield from _run(client, iter(jobs), timeout, retries, stop, total, fail_fast)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
            pool.close_thread_workers()   # its threads' worker processes (reaped: no orphans)


def _run(client, jobs, timeout, retries, stop, total, fail_fast):
    from dask.distributed import as_completed

    threads = max(1, sum(client.nthreads().values()))
    run = uuid.uuid4().hex[:12]   # keys unique to this batch: another on the same cluster has its own
    pending, chunks = as_completed(), {}   # chunks: key -> the ids of its jobs
    # an item's time: the mean of the last chunk's (a worker's first items, cold, take longest)
    state = {"submitted": 0, "last": 1, "item_seconds": None}

    def submit():
        if stop():
            return
        if fail_fast:
            n = 1
        else:
            left = None if total is None else total - state["submitted"]
            n = chunk_size(state["last"], state["item_seconds"], left, threads)
        chunk = [job for job in (next(jobs, None) for _ in range(n)) if job is not None]
        if not chunk:
            return
        key = f"meshtool-batch-{run}-{chunk[0]['id']}"
        chunks[key] = [job["id"] for job in chunk]
        pending.add(client.submit(_task, chunk, timeout, retries, key=key, pure=False))
        state["submitted"] += len(chunk)
        state["last"] = len(chunk)

    for _ in range(threads * (1 if fail_fast else WINDOW)):
        submit()
    for future in pending:
        results = _results(future, chunks.pop(future.key))
        state["item_seconds"] = sum(r.get("seconds") or 0.0 for r in results) / len(results)
        yield from results
        submit()


def _results(future, ids):
    from .pool import failure

    try:
        return future.result()
    except Exception as exc:   # KilledWorker: the task's workers kept dying
        return [failure({"id": i}, "crashed", f"{type(exc).__name__}: {exc}", 0.0) for i in ids]
