"""The same batch over a dask.distributed cluster: --scheduler tcp://host:8786, or `local`.

Each item is one task: it runs on its dask worker thread's own long-lived meshtool worker process
(pool.run_one: the same timeout and crash handling as the local pool), its URL inputs and outputs
staged there (remote.py). A dask worker lost mid-run has its tasks re-run by the scheduler.
`local` starts a LocalCluster of `jobs` single-threaded workers in this process (threads: each
drives a worker process, which does the work).
"""

from __future__ import annotations

import click

INSTALL_HINT = ("--scheduler needs dask.distributed: pip install 'dask[distributed]' fsspec "
                "(or `pip install meshtool[dask]`)")
WINDOW = 4   # tasks in flight per worker thread: a 10,000-item run holds a few futures, not all


def _task(job, timeout, retries):
    from .pool import run_one
    from .remote import staged

    with staged(job) as args:
        return run_one({**job, "args": args, "path": None, "output": None}, timeout, retries)


def run_dask(address: str, jobs, size: int, timeout: float | None, retries: int, stop):
    """Yield each job's result as it finishes; stop() -> True ends submitting."""
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise click.UsageError(INSTALL_HINT) from None
    cluster = None
    if address == "local":
        cluster = LocalCluster(n_workers=size, threads_per_worker=1, processes=False,
                               dashboard_address=None)
        client = Client(cluster)
    else:
        client = Client(address, timeout="20s")
    try:
        threads = max(1, sum(client.nthreads().values()))
        jobs = iter(jobs)
        pending = as_completed()
        in_flight = 0

        def submit(n):
            nonlocal in_flight
            for _ in range(n):
                job = next(jobs, None)
                if job is None or stop():
                    return
                pending.add(client.submit(_task, job, timeout, retries, key=f"meshtool-batch-{job['id']}",
                                          pure=False))
                in_flight += 1

        submit(threads * WINDOW)
        for future in pending:
            in_flight -= 1
            yield _result(future)
            submit(1)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _result(future):
    from .pool import failure

    try:
        return future.result()
    except Exception as exc:   # KilledWorker: the task's workers kept dying
        job_id = int(future.key.rsplit("-", 1)[1])
        return failure({"id": job_id}, "crashed", f"{type(exc).__name__}: {exc}", 0.0)
