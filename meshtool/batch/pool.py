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


class WorkerDied(Exception):
    pass


class WorkerProcess:
    def __init__(self):
        env = dict(os.environ)
        # the worker imports the same meshtool as this process (a tree on PYTHONPATH included)
        root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
        env["PYTHONPATH"] = os.pathsep.join([root, *filter(None, [env.get("PYTHONPATH")])])
        self.proc = subprocess.Popen([sys.executable, "-m", "meshtool.batch.worker"], env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0)
        self.ready = False
        self.job = None
        self.started = 0.0
        self._buffer = bytearray()   # what was read past the last whole message

    @property
    def pid(self) -> int:
        return self.proc.pid

    def fileno(self) -> int:
        return self.proc.stdout.fileno()

    def send(self, job: dict) -> None:
        self.job, self.started = job, time.monotonic()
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
        return message

    def death(self) -> str:
        code = self.proc.wait()
        if code < 0:
            return f"worker {self.pid} killed by {signal.Signals(-code).name}"
        return f"worker {self.pid} exited with status {code}"

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        for stream in (self.proc.stdin, self.proc.stdout):
            try:
                stream.close()
            except OSError:
                pass

    def close(self) -> None:
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=5)
        except (OSError, subprocess.TimeoutExpired):
            self.kill()


def failure(job: dict, status: str, error: str, seconds: float) -> dict:
    return {"id": job["id"], "status": status, "exit": None, "seconds": seconds, "output": "",
            "stderr": "", "report": None, "error": error}


class LocalPool:
    """run(jobs) yields each job's result as it finishes; stop() ends dispatching (--fail-fast)."""

    def __init__(self, jobs: int, timeout: float | None = None, retries: int = 0):
        self.size, self.timeout, self.retries = jobs, timeout, retries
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
                    if w.ready and w.job is None and not self.stopped:
                        job = again.popleft() if again else next(jobs, None)
                        if job is not None:
                            w.send(job)
                if all(w.job is None for w in workers) and (self.stopped or not self._more(jobs, again)):
                    return
                idle = False   # a worker became free: dispatch before waiting again
                for i, w in enumerate(list(workers)):
                    was_busy, was_ready = w.job is not None, w.ready
                    result = self._poll(w, tries, again)
                    if result is not None:
                        yield result
                    if w.proc.returncode is not None:   # dead or killed: a fresh one takes its place
                        workers[i] = self._start()
                    idle |= (was_busy and w.job is None) or (w.ready and not was_ready)
                if not idle:
                    self._wait(workers)
        finally:
            for w in workers:
                w.kill() if w.job is not None else w.close()

    def _more(self, jobs, again):
        if again:
            return True
        job = next(jobs, None)
        if job is None:
            return False
        again.append(job)
        return True

    def _start(self) -> WorkerProcess:
        w = WorkerProcess()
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
            job, seconds = w.job, time.monotonic() - w.started
            w.kill()
            w.job = None
            return failure(job, "timeout", f"timed out after {self.timeout:g} s (worker killed)", seconds)
        if not w.has_message() and not wait([w.proc.stdout], timeout=0):
            return None
        try:
            message = w.receive()
        except (WorkerDied, ValueError) as exc:
            job, w.job = w.job, None
            w.kill()
            if job is None:
                return None
            tries[job["id"]] += 1
            if tries[job["id"]] <= self.retries:
                again.append(job)
                return None
            return failure(job, "crashed", str(exc), time.monotonic() - w.started)
        if "ready" in message:
            return None
        w.job = None
        tries.pop(message["id"], None)
        return message


_local = threading.local()


def run_one(job: dict, timeout: float | None = None, retries: int = 0) -> dict:
    """Run one job on this thread's own long-lived worker process (what a dask task does)."""
    for attempt in range(retries + 1):
        w = getattr(_local, "worker", None)
        if w is None or w.proc.returncode is not None:
            w = _local.worker = WorkerProcess()
            while not w.ready:
                try:
                    w.receive()
                except WorkerDied as exc:
                    return failure(job, "crashed", f"worker did not start: {exc}", 0.0)
        w.send(job)
        if not w.has_message() and not wait([w.proc.stdout], timeout=timeout):
            w.kill()
            return failure(job, "timeout", f"timed out after {timeout:g} s (worker killed)",
                           time.monotonic() - w.started)
        try:
            message = w.receive()
            w.job = None
            return message
        except (WorkerDied, ValueError) as exc:
            w.kill()
            if attempt == retries:
                return failure(job, "crashed", str(exc), time.monotonic() - w.started)
    raise AssertionError("unreachable")
