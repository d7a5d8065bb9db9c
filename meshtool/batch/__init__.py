"""meshtool batch: run one meshtool command over many meshes, in long-lived worker processes.

    items.expand(inputs, pattern, from_list) -> [Item]     what to run on (files, dirs, globs, URLs)
    items.command_args(template, item, out) -> [str]       the command line of one item
    worker                                                 the worker process (`python -m ...worker`)
    pool.LocalPool(jobs, timeout, retries)                 the local scheduler (watchdog, retries)
    distributed.run_dask(address, ...)                     the same over a dask.distributed cluster
    report                                                 JSONL, JUnit, the summary table, progress
    run.run_batch(...) -> exit code                        all of it, as the CLI runs it

This package sits beside meshtool.cli (its workers run meshtool.cli.main in-process).
"""

from .run import STATUSES, run_batch

__all__ = ["STATUSES", "run_batch"]
