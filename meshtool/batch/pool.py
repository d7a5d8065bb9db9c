"""The local scheduler: N long-lived worker processes, a watchdog for --timeout, --retries.

A worker is `python -m meshtool.batch.worker` (a plain subprocess, so it may run anywhere a
process may start children, a dask worker included). A job past its timeout has its worker
killed and replaced; a worker that dies under a job (killed, out of memory, a crash in native
code) is replaced and the job run again up to `retries` times, then reported as crashed.
"""

from __future__ import annotations

import collections
import json
import os
import signal
import subprocess
import sys
import threading
import time
from multiprocessing.connection import wait

PARENT_ENV = "MESHTOOL_BATCH_PARENT"   # set for a tied worker: the pid it dies with
KILL_GRACE = 5.0   # seconds a worker asked to end (SIGTERM) has to clean up before SIGKILL
TIMEOUT_GRACE = 1.0   # the same for a worker whose item timed out (the pool waits meanwhile)


class WorkerDied(Exception):
    pass


class WorkerProcess:
    """One worker process. tied: it is killed when this process dies (Linux; see worker.tie_to_parent),
    for a worker started by the thread that will outlive it (the local pool's); not for the dask
    workers' processes, whose starting thread may end before them."""

    def __init__(self, tied: bool = False):
        env = dict(os.environ)
        # the worker imports the same meshtool as this process (a tree on PYTHONPATH included)
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")])])
        env.pop(PARENT_ENV, None)
        if tied:
            env[PARENT_ENV] = str(os.getpid())
        self.proc = subprocess.Popen([sys.executable, "-m", "meshtool.batch.worker"], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0)
        self.ready = False
        self.queue = collections.deque()   # the jobs sent and not answered, the running one first
        self.started = 0.0   # when the running job started (as far as this process can tell)
        self._buffer = bytearray()   # what was read past the last whole message

    @property
    def pid(self) -> int:
        return self.proc.pid

    def fileno(self) -> int:
        return self.proc.stdout.fileno()

    @property
    def job(self) -> dict | None:
        """The job the worker runs now (None: idle)."""
        return self.queue[0] if self.queue else None

    def send(self, job: dict) -> None:
        if not self.queue:
            self.started = time.monotonic()
        self.queue.append(job)
        try:
            self.proc.stdin.write((json.dumps(job) + "\n").encode())
        except OSError:
            pass   # it died: the read that follows sees EOF

    def has_message(self) -> bool:
        """A whole message is already read (wait() on the pipe would not say so)."""
        return b"\n" in self._buffer

    def receive(self) -> dict:
        # the pipe is unbuffered (so that wait() on it tells the truth) and readline() on it reads
        # one byte per system call: read in blocks and keep what follows the line instead
        fd, buffer = self.fileno(), self._buffer
        end = buffer.find(b"\n")
        while end < 0:
            chunk = os.read(fd, 1 << 16)
            if not chunk:
                raise WorkerDied(self.death())
            buffer += chunk
            end = buffer.find(b"\n", len(buffer) - len(chunk))
        line = bytes(buffer[:end])
        del buffer[:end + 1]
        message = json.loads(line)
        if "ready" in message:
            self.ready = True
        elif self.queue:   # the running job's answer: the next one sent has started
            self.queue.popleft()
            self.started = time.monotonic()
        return message

    def death(self) -> str:
        code = self.proc.wait()
        if code < 0:
            return f"worker {self.pid} killed by {signal.Signals(-code).name}"
        return f"worker {self.pid} exited with status {code}"

    def terminate(self) -> None:
        """Ask the worker to end (SIGTERM): the command it runs removes its temporary output file
        (meshtool.output) and the worker then exits (worker.serve); an idle one just ends."""
        if self.proc.poll() is None:
            try:
                self.proc.terminate()
            except OSError:
                pass

    def kill(self, grace: float = KILL_GRACE) -> None:
        """End the worker: SIGTERM, then SIGKILL if it has not ended within `grace` seconds."""
        self.terminate()
        self.reap(time.monotonic() + grace)

    def reap(self, deadline: float) -> None:
        """Wait for the worker to end until `deadline` (time.monotonic()), then SIGKILL it."""
        try:
            self.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            self.proc.kill()
        self.proc.wait()
        self._close_pipes()

    def close(self) -> None:
        """End an idle worker: its standard input closes, it exits (killed after 5 s)."""
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=5)
        except (OSError, subprocess.TimeoutExpired):
            self.kill()
        self._close_pipes()

    def _close_pipes(self) -> None:
        for stream in (self.proc.stdin, self.proc.stdout):
            try:
                stream.close()
            except OSError:
                pass


def end_workers(workers) -> None:
    """End every worker at once: the busy ones by SIGTERM (their commands remove their temporary
    files: an interrupted batch leaves none), the idle ones by closing their input; SIGKILL for
    any still there after KILL_GRACE seconds."""
    busy = [w for w in workers if w.queue]
    for w in busy:
        w.terminate()
    for w in workers:
        if not w.queue:
            try:
                w.proc.stdin.close()
            except OSError:
                pass
    deadline = time.monotonic() + KILL_GRACE
    for w in workers:
        w.reap(deadline)


def failure(job: dict, status: str, error: str, seconds: float) -> dict:
    return {"id": job["id"], "status": status, "exit": None, "seconds": seconds, "output": "",
            "stderr": "", "report": None, "error": error}


class LocalPool:
    """run(jobs) yields each job's result as it finishes; stop() ends dispatching (--fail-fast).

    `ahead` jobs wait in each worker's pipe behind the one it runs, so that it starts the next the
    moment it finishes one instead of waiting for this process to be scheduled, read the result and
    answer (on a loaded machine that round trip is what a small item costs most). A job waiting
    there has its --timeout counted from when the job before it answered. With `ahead` 0 a job is
    sent only to an idle worker (--fail-fast: nothing is started after the first failure)."""

    def __init__(self, jobs: int, timeout: float | None = None, retries: int = 0, ahead: int = 1):
        self.size, self.timeout, self.retries, self.ahead = jobs, timeout, retries, ahead
        self.stopped = False
        self.worker_pids: set[int] = set()

    def stop(self) -> None:
        self.stopped = True

    def run(self, jobs):
        jobs = iter(jobs)
        again = collections.deque()
        tries = collections.Counter()
        workers = [self._start() for _ in range(self.size)]
        try:
            while True:
                for w in workers:
                    while w.ready and len(w.queue) <= self.ahead and not self.stopped:
                        job = again.popleft() if again else next(jobs, None)
                        if job is None:
                            break
                        w.send(job)
                if all(w.job is None for w in workers) and (self.stopped or not self._more(jobs, again)):
                    return
                idle = False   # a worker has room: dispatch before waiting again
                for i, w in enumerate(list(workers)):
                    was_queued, was_ready = len(w.queue), w.ready
                    result = self._poll(w, tries, again)
                    if result is not None:
                        yield result
                    if w.proc.returncode is not None:   # dead or killed: a fresh one takes its place
                        workers[i] = self._start()
                    idle |= len(w.queue) < was_queued or (w.ready and not was_ready)
                if not idle:
                    self._wait(workers)
        finally:
            end_workers(workers)

    def _more(self, jobs, again):
        if again:
            return True
        job = next(jobs, None)
        if job is None:
            return False
        again.append(job)
        return True

    def _start(self) -> WorkerProcess:
        w = WorkerProcess(tied=True)
        self.worker_pids.add(w.pid)
        return w

    def _wait(self, workers):
        if any(w.has_message() for w in workers):
            return
        deadline = None
        if self.timeout:
            starts = [w.started for w in workers if w.job is not None]
            if starts:
                deadline = max(0.0, min(starts) + self.timeout - time.monotonic())
        wait([w.proc.stdout for w in workers], timeout=min(deadline, 1.0) if deadline is not None else 1.0)

    def _poll(self, w: WorkerProcess, tries, again):
        """The result w has for us now (one message at most), or None."""
        if w.job is not None and self.timeout and time.monotonic() - w.started > self.timeout:
            job, seconds = w.queue.popleft(), time.monotonic() - w.started
            self._requeue(w, again)
            return failure(job, "timeout", f"timed out after {self.timeout:g} s (worker killed)", seconds)
        if not w.has_message() and not wait([w.proc.stdout], timeout=0):
            return None
        try:
            message = w.receive()
        except (WorkerDied, ValueError) as exc:
            job = w.queue.popleft() if w.queue else None
            self._requeue(w, again)
            if job is None:
                return None
            tries[job["id"]] += 1
            if tries[job["id"]] <= self.retries:
                again.append(job)
                return None
            del tries[job["id"]]   # only counters of jobs still to finish are kept
            return failure(job, "crashed", str(exc), time.monotonic() - w.started)
        if "ready" in message:
            return None
        tries.pop(message["id"], None)
        return message

    @staticmethod
    def _requeue(w: WorkerProcess, again) -> None:
        """Kill w; the jobs waiting behind its running one go first to the next worker (not a try)."""
        w.kill(TIMEOUT_GRACE)
        again.extendleft(reversed(w.queue))
        w.queue.clear()


_local = threading.local()
_spare: list[WorkerProcess] = []   # started ahead (prestart) for the threads that have none yet
_threads_workers: list[WorkerProcess] = []   # every one run_chunk started, for close_thread_workers
_lock = threading.Lock()


def prestart(n: int) -> None:
    """Start n worker processes now, for the threads of this process that will call run_chunk
    (a local dask cluster): they import meshtool while the cluster starts."""
    with _lock:
        _spare.extend(WorkerProcess() for _ in range(n))


def close_thread_workers() -> None:
    """Close (and reap) the worker processes of this process's threads and the spare ones: the
    threads of a local dask cluster that has closed."""
    with _lock:
        workers = [*_spare, *_threads_workers]
        _spare.clear()
        _threads_workers.clear()
    end_workers(workers)


def _thread_worker() -> WorkerProcess:
    """This thread's long-lived worker process, started (or replaced) when it has none; ready."""
    w = getattr(_local, "worker", None)
    if w is not None and w.queue:   # left busy by a chunk that was abandoned: its answers are stale
        w.kill(TIMEOUT_GRACE)
    if w is None or w.proc.returncode is not None:
        with _lock:
            if w is not None and w in _threads_workers:
                _threads_workers.remove(w)
            w = _spare.pop() if _spare else WorkerProcess()
            _threads_workers.append(w)
        _local.worker = w
    while not w.ready:
        w.receive()   # WorkerDied: it did not start
    return w


def run_chunk(jobs: list[dict], timeout: float | None = None, retries: int = 0):
    """Yield the results of jobs (what a dask task runs) on this thread's long-lived worker process,
    the next job waiting in its pipe as in LocalPool (so it starts the moment one finishes; its
    --timeout counts from then). The same timeout and crash handling as LocalPool: a job past its
    timeout has the worker killed and replaced; a worker that dies under a job is replaced and the
    job run again up to `retries` times; the jobs waiting behind it go to the new worker."""
    todo, tries, w = collections.deque(jobs), collections.Counter(), None
    while todo or (w is not None and w.queue):
        if w is None or w.proc.returncode is not None:
            try:
                w = _thread_worker()
            except WorkerDied as exc:
                yield from (failure(job, "crashed", f"worker did not start: {exc}", 0.0) for job in todo)
                return
        while todo and len(w.queue) < 2:
            w.send(todo.popleft())
        left = None if not timeout else max(0.0, w.started + timeout - time.monotonic())
        if not w.has_message() and not wait([w.proc.stdout], timeout=left):
            job, seconds = _drop(w, todo)
            yield failure(job, "timeout", f"timed out after {timeout:g} s (worker killed)", seconds)
            continue
        try:
            message = w.receive()
        except (WorkerDied, ValueError) as exc:
            job, seconds = _drop(w, todo)
            tries[job["id"]] += 1
            if tries[job["id"]] <= retries:
                todo.appendleft(job)
            else:
                yield failure(job, "crashed", str(exc), seconds)
            continue
        yield message


def _drop(w: WorkerProcess, todo) -> tuple[dict, float]:
    """Kill w; (its running job, how long it ran); the jobs waiting behind it go back first in todo."""
    job, seconds = w.queue.popleft(), time.monotonic() - w.started
    todo.extendleft(reversed(w.queue))
    w.queue.clear()
    w.kill(TIMEOUT_GRACE)
    return job, seconds
