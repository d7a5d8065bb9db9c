"""What a batch tells: the JSONL report (streamed, one line per item as it finishes), the JUnit
file (one testcase per item), the progress display and the summary table at the end."""

from __future__ import annotations

import collections
import heapq
import json
import os
import re
import sys
import tempfile
import time
from xml.sax.saxutils import escape, quoteattr

FIELDS = ("path", "command", "status", "exit", "seconds", "output", "report", "error")


class JsonlReport:
    """One JSON line per item, flushed as it is written, so a killed batch keeps what finished
    (which is what --resume reads). Appends with --resume: the last line of a path wins."""

    def __init__(self, path: str, append: bool):
        from ..output import open_log

        self._fh = open_log(path, append)

    def write(self, record: dict) -> None:
        self._fh.write(json.dumps({k: record.get(k) for k in FIELDS}) + "\n")
        self._fh.flush()

    def close(self) -> None:
        self._fh.close()


def finished_items(path: str) -> dict[str, dict]:
    """path -> its last record in an existing report (unreadable lines are skipped)."""
    done = {}
    try:
        with open(path, encoding="utf-8") as fh:
            for line in fh:
                try:
                    record = json.loads(line)
                    done[record["path"]] = record
                except (ValueError, KeyError, TypeError):
                    continue
    except FileNotFoundError:
        pass
    return done


class JUnitReport:
    """Testcases streamed into a temporary file, wrapped in their <testsuite> at the end (written
    through meshtool.output, atomically)."""

    KIND = {"check_failed": "failure", "bad_input": "error", "timeout": "error", "crashed": "error"}

    def __init__(self, path: str):
        self.path = path
        self._body = tempfile.TemporaryFile("w+", encoding="utf-8")   # noqa: SIM115
        self.counts = collections.Counter()
        self.seconds = 0.0

    def write(self, record: dict) -> None:
        status = record["status"]
        kind = self.KIND.get(status)
        self.counts[kind or "ok"] += 1
        self.counts["tests"] += 1
        self.seconds += record.get("seconds") or 0.0
        head = (f'  <testcase classname="meshtool.batch" name={quoteattr(_xml_text(record["path"]))} '
                f'time="{record.get("seconds") or 0:.3f}"')
        if kind is None and not record.get("output"):
            self._body.write(head + "/>\n")
            return
        self._body.write(head + ">\n")
        if kind:
            message = f"{status} (exit {record.get('exit')})"
            self._body.write(f"    <{kind} type={quoteattr(status)} message={quoteattr(message)}>"
                             f"{escape(_xml_text(record.get('error') or ''))}</{kind}>\n")
        if record.get("output"):
            self._body.write(f"    <system-out>{escape(_xml_text(record['output']))}</system-out>\n")
        self._body.write("  </testcase>\n")

    def close(self) -> None:
        from ..output import open_output

        c = self.counts
        head = (f'<?xml version="1.0" encoding="utf-8"?>\n<testsuites>\n<testsuite name="meshtool batch" '
                f'tests="{c["tests"]}" failures="{c["failure"]}" errors="{c["error"]}" skipped="0" '
                f'time="{self.seconds:.3f}">\n')
        self._body.seek(0)
        with open_output(self.path) as out:
            out.write(head.encode())
            while chunk := self._body.read(1 << 16):
                out.write(chunk.encode())
            out.write(b"</testsuite>\n</testsuites>\n")
        self._body.close()


_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f]")


def _xml_text(text: str) -> str:
    """Drop the characters XML 1.0 cannot hold (control characters other than tab and newlines);
    bytes of a file name that are not UTF-8 (surrogate-escaped) become U+FFFD."""
    return _NOT_XML.sub("", _shown(text))


class Passthrough:
    """The items' standard output on this process's standard output, in item order (an item's
    waits for the items before it), and what is said about the items at the end: each one that
    failed, with its first error line, and each whose output was too big to be passed on (the
    first MAX_NOTES in item order; the others are counted: the report has them all)."""

    MAX_NOTES = 100

    def __init__(self):
        self.next = 0
        self.waiting: dict[int, str] = {}
        self._notes: list[tuple[int, str]] = []   # a max-heap by item (index negated): the first kept
        self._dropped = 0

    def add(self, index: int, record: dict, truncated: bool = False) -> None:
        text = record.get("output") or ""
        if truncated:
            self._note(index, f"batch: {_shown(record['path'])}: {text[1:-1]}: not shown "
                              "(write it to a file with -o or --out)")
            text = ""
        if record["status"] != "ok":
            error = (record.get("error") or "").strip().splitlines()
            first = error[0].removeprefix("meshtool: error: ") if error else f"exit {record.get('exit')}"
            self._note(index, f"batch: {record['status']}: {_shown(record['path'])}: {first}")
        self.waiting[index] = text
        while self.next in self.waiting:
            self._write(self.waiting.pop(self.next))
            self.next += 1

    def close(self) -> None:
        """Write what waits for items that never finished (--fail-fast, an interrupted run)."""
        for index in sorted(self.waiting):
            self._write(self.waiting.pop(index))

    def _note(self, index: int, line: str) -> None:
        entry = (-index, len(self._notes) + self._dropped, line)
        if len(self._notes) < self.MAX_NOTES:
            heapq.heappush(self._notes, entry)
        else:
            heapq.heappushpop(self._notes, entry)   # drops the note of the latest item
            self._dropped += 1

    def notes(self) -> list[str]:
        lines = [line for _, _, line in sorted(self._notes, key=lambda n: (-n[0], n[1]))]
        if self._dropped:
            lines.append(f"batch: ... and {self._dropped} more (--report lists every item)")
        return lines

    @staticmethod
    def _write(text: str) -> None:
        if text:
            from ..output import write_bytes

            write_bytes(_shown(text).encode("utf-8"), "-")


def _shown(text: str) -> str:
    """`text` as UTF-8 can hold it: the bytes of a file name that are not UTF-8 (surrogate-escaped,
    as Python gives such a name) and any other lone surrogate become U+FFFD."""
    try:
        data = text.encode("utf-8", "surrogateescape")
    except UnicodeEncodeError:
        data = text.encode("utf-8", "surrogatepass")
    return data.decode("utf-8", "replace")


class Summary:
    """Counts by status, the slowest items and the total time, in constant memory."""

    def __init__(self, slowest: int = 5):
        self.counts = collections.Counter()
        self.slowest: list[tuple[float, str]] = []
        self.keep = slowest
        self.start = time.monotonic()
        self.item_seconds = 0.0

    def add(self, record: dict) -> None:
        self.counts[record["status"]] += 1
        seconds = record.get("seconds") or 0.0
        self.item_seconds += seconds
        entry = (seconds, record["path"])
        if len(self.slowest) < self.keep:
            heapq.heappush(self.slowest, entry)
        else:
            heapq.heappushpop(self.slowest, entry)

    def table(self, statuses, skipped: int = 0, not_run: int = 0) -> str:
        total = time.monotonic() - self.start
        done = sum(self.counts.values())
        lines = ["batch: " + ", ".join(f"{self.counts[s]} {s}" for s in statuses)
                 + (f", {skipped} skipped (done before)" if skipped else "")
                 + (f", {not_run} not run (--fail-fast)" if not_run else "")]
        rate = f", {done / total:.1f} items/s" if total > 0 and done else ""
        lines.append(f"batch: {done} items in {total:.2f} s{rate} ({self.item_seconds:.2f} s in commands)")
        for seconds, path in sorted(self.slowest, reverse=True)[:self.keep if done > 1 else 0]:
            lines.append(f"  slowest: {seconds:8.3f} s  {path}")
        return "\n".join(lines)


class Progress:
    """--progress: `bar` (rich when installed, else a line redrawn in place, on a terminal), `plain`
    (a line every 10% or 10 s: what CI gets), `none`; `auto` picks bar on a terminal, else plain."""

    def __init__(self, total: int, mode: str = "auto", stream=None):
        self.stream = stream or sys.stderr
        if mode == "auto":
            mode = "bar" if _isatty(self.stream) else "plain"
        self.mode, self.total, self.done = mode, total, 0
        self.start = self._last = time.monotonic()
        self._next_tenth = 1   # the plain line comes when done reaches this tenth of total (integers)
        self._rich = None
        if mode == "bar":
            self._rich = _rich_bar(total, self.stream)

    def update(self, status: str) -> None:
        self.done += 1
        now = time.monotonic()
        if self._rich is not None:
            rate = self.done / (now - self.start) if now > self.start else 0.0
            self._rich[0].update(self._rich[1], advance=1, rate=f"{rate:.1f} items/s")
            return
        if self.mode == "bar":
            self.stream.write("\r" + self._line(now) + "\x1b[K")
            self.stream.flush()
        elif self.mode == "plain":
            tenth = 10 * self.done // self.total if self.total else 10
            if tenth >= self._next_tenth or now - self._last >= 10:
                self._next_tenth = tenth + 1
                self._last = now
                self.stream.write(self._line(now) + "\n")
                self.stream.flush()

    def _line(self, now: float) -> str:
        elapsed = now - self.start
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else 0.0
        percent = 100 * self.done // self.total if self.total else 100
        return (f"batch: {self.done}/{self.total} ({percent}%), {rate:.1f} items/s, "
                f"ETA {eta:.0f} s")

    def close(self) -> None:
        if self._rich is not None:
            self._rich[0].stop()
        elif self.mode == "bar":
            self.stream.write("\n")


def _isatty(stream) -> bool:
    try:
        return stream.isatty() and os.environ.get("TERM") != "dumb"
    except (AttributeError, ValueError):
        return False


def _rich_bar(total: int, stream):
    try:
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TaskProgressColumn,
            TextColumn,
            TimeRemainingColumn,
        )
    except ImportError:
        return None
    progress = Progress(TextColumn("batch"), BarColumn(), MofNCompleteColumn(), TaskProgressColumn(),
                        TextColumn("{task.fields[rate]}"), TextColumn("ETA"), TimeRemainingColumn(),
                        console=Console(file=stream))
    progress.start()
    return progress, progress.add_task("batch", total=total, rate="")
