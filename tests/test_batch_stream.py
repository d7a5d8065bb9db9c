"""meshtool batch keeps constant state per run, whatever the number of items: the plain progress
prints a line per tenth, the summary keeps the slowest five, the JSONL report is on disk line by
line, the JUnit body goes to a temporary file; --fail-fast starts nothing after the first failure."""

from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ET

from conftest import DATA, run_meshtool

from meshtool.batch import report as R


def _record(i, status="ok", seconds=None):
    return {"path": f"m{i:04d}.obj", "command": f"meshtool info m{i:04d}.obj", "status": status,
            "exit": 0 if status == "ok" else 3, "seconds": i / 1000 if seconds is None else seconds,
            "output": "", "report": {"faces": i}, "error": None if status == "ok" else "bad"}


def test_plain_progress_prints_one_line_per_tenth():
    stream = io.StringIO()
    bar = R.Progress(1000, "plain", stream)
    for _ in range(1000):
        bar.update("ok")
    bar.close()
    lines = stream.getvalue().splitlines()
    assert [line.split(" (")[0] for line in lines] == [f"batch: {k}00/1000" for k in range(1, 11)]
    assert lines[-1].startswith("batch: 1000/1000 (100%), ")
    assert sorted(vars(bar)) == ["_last", "_next_tenth", "_rich", "done", "mode", "start", "stream",
                                 "total"]


def test_summary_keeps_the_five_slowest_only():
    summary = R.Summary()
    for i in range(1000):
        summary.add(_record(i, "ok" if i % 100 else "bad_input"))
    assert len(summary.slowest) == 5
    assert summary.counts == {"ok": 990, "bad_input": 10}
    table = summary.table(("ok", "bad_input"))
    assert table.splitlines()[0] == "batch: 990 ok, 10 bad_input"
    assert [line.split()[-1] for line in table.splitlines()[2:]] == [
        "m0999.obj", "m0998.obj", "m0997.obj", "m0996.obj", "m0995.obj"]


def test_jsonl_lines_are_on_disk_as_written_and_junit_body_is_not_in_memory(tmp_path):
    jsonl = R.JsonlReport(str(tmp_path / "r.jsonl"), append=False)
    junit = R.JUnitReport(str(tmp_path / "j.xml"))
    for i in range(300):
        record = _record(i, "bad_input" if i == 7 else "ok")
        jsonl.write(record)
        junit.write(record)
        if i == 7:
            lines = (tmp_path / "r.jsonl").read_text().splitlines()
            assert len(lines) == 8 and json.loads(lines[-1])["status"] == "bad_input"
    assert not (tmp_path / "j.xml").exists()   # written whole, atomically, at the end
    assert sorted(vars(junit)) == ["_body", "counts", "path", "seconds"]
    jsonl.close()
    junit.close()
    suite = ET.parse(tmp_path / "j.xml").getroot().find("testsuite")
    assert (suite.get("tests"), suite.get("errors"), suite.get("failures")) == ("300", "1", "0")
    assert [c.get("name") for c in suite.iter("testcase") if c.find("error") is not None] == ["m0007.obj"]


def test_fail_fast_starts_nothing_after_the_first_failure(tmp_path):
    broken = tmp_path / "broken.obj"
    broken.write_text("v 0 0 0\nf 1 2 3\n")
    report = tmp_path / "r.jsonl"
    code, _, stderr = run_meshtool("batch", broken, DATA / "cube.obj", DATA / "sphere.obj", "--jobs", "1",
                                   "--fail-fast", "--report", report, "--progress", "none", "--", "info")
    assert code == 3, stderr
    assert [json.loads(line)["path"] for line in report.read_text().splitlines()] == [str(broken)]
    assert "batch: 0 ok, 0 check_failed, 1 bad_input, 0 timeout, 0 crashed, 2 not run (--fail-fast)" in stderr
