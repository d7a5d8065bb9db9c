"""The fuzz harness (fuzz/) in CI: a short coverage-guided pass over every target, the replay of every
saved regression, and the checks themselves (each kind of broken promise is caught and named)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import DATA, ROOT

sys.path.insert(0, str(ROOT))
from fuzz import harness  # noqa: E402
from fuzz.run import is_known  # noqa: E402
from fuzz.seeds import seeds_for  # noqa: E402

REGRESSIONS = ROOT / "fuzz" / "regressions"
ENTRIES = [line.split(None, 3) for line in (REGRESSIONS / "index.txt").read_text("utf-8").splitlines()
           if line.strip() and not line.startswith("#")]


def test_short_fuzz_pass_finds_nothing_new(tmp_path):
    """~10 s of atheris over all targets in one process (the `mix` target); fails on any finding that
    fuzz/known.txt does not list, printing each one's reason."""
    pytest.importorskip("atheris")
    start = time.monotonic()
    proc = subprocess.run(
        # a fixed seed and a fixed number of inputs: the same inputs on every machine, so a CI run
        # fails only on a real change, not on how far a time budget got (make fuzz explores)
        [sys.executable, "-m", "fuzz.run", "mix", "--runs", "20000", "--seed", "1", "--slow", "5",
         "--corpus", str(tmp_path / "corpus"), "--findings", str(tmp_path / "findings")],
        cwd=ROOT, capture_output=True, text=True, timeout=60,
        env={**os.environ, "PYTHONPATH": str(ROOT)})
    took = time.monotonic() - start
    lines = proc.stdout.splitlines()
    row = next(line.split() for line in lines if line.startswith("mix "))
    assert int(row[1]) >= 100, proc.stdout + proc.stderr  # inputs run
    new = [line for line in lines if line.startswith("  mix/") and "[known]" not in line]
    details = [p.read_text() for p in sorted((tmp_path / "findings" / "mix").glob("*.txt"))]
    assert proc.returncode == 0 and not new, "\n".join(new + details)
    assert took < 45  # ~12 s on a quiet machine; 33 s seen with two other suites running beside it


REPLAY = """
import json, sys
from fuzz.harness import check
for name, target in json.loads(sys.argv[1]):
    print(json.dumps([name, None]), flush=True)  # a crash (signal) leaves this line last
    print(json.dumps([name, check(target, open("fuzz/regressions/" + name, "rb").read(), slow=5.0)]),
          flush=True)
"""


@pytest.fixture(scope="module")
def replayed():
    """{file: reason or None} for every regression, checked in a child process: one of them is a
    segfault, and a regression there must fail this test, not kill pytest."""
    proc = subprocess.run([sys.executable, "-c", REPLAY, json.dumps([e[:2] for e in ENTRIES])],
                          cwd=ROOT, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    results = dict(json.loads(line) for line in proc.stdout.splitlines() if line.startswith("["))
    if proc.returncode != 0:
        last = proc.stdout.splitlines()[-1] if proc.stdout else "?"
        results[json.loads(last)[0]] = f"the replay died (exit {proc.returncode}): {proc.stderr[-2000:]}"
    return results


@pytest.mark.parametrize("entry", ENTRIES, ids=[e[0] for e in ENTRIES])
def test_regression_replays(entry, replayed):
    name, target, status, note = entry
    assert name in replayed, f"{name} was not replayed"
    reason = replayed[name]
    if status == "open":
        if reason is None:
            pytest.xfail(f"{name} no longer fails: its fix landed; mark it fixed in index.txt")
        assert is_known(target, reason), f"{name} fails in a way fuzz/known.txt does not list: {reason}"
        pytest.xfail(f"open: {note}")
    assert reason is None, f"{name} ({note}): {reason}"


def test_every_regression_file_is_listed():
    files = sorted(p.name for p in REGRESSIONS.iterdir() if p.name != "index.txt")
    assert files == sorted(e[0] for e in ENTRIES)
    assert {e[1] for e in ENTRIES} <= set(harness.TARGETS)
    assert {e[2] for e in ENTRIES} <= {"open", "fixed"}


@pytest.mark.parametrize("path", sorted((DATA / "bad").glob("*.obj")), ids=lambda p: p.name)
def test_bad_files_pass_every_check(path):
    """data/bad/ is bad input: every target treats it as such (an InputError), with no finding."""
    data = path.read_bytes()
    for target in ("reader", "info", "convert", "normals", "triangulate"):
        assert harness.check(target, data) is None, (target, path.name)
    assert harness.read(data) is None


@pytest.mark.parametrize("target", [t for t in harness.TARGETS if t != "mix"])
def test_seeds_give_no_new_finding(target):
    seeds = seeds_for(target)
    assert len(seeds) >= (18 if target == "expr" else 10)
    reasons = {name: harness.check(target, data) for name, data in seeds.items()}
    assert {n: r for n, r in reasons.items() if r and not is_known(target, r)} == {}


# ------------------------------------------------------------------ the checks catch what they should

TRI = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"


def test_an_unexpected_exception_is_a_finding(monkeypatch):
    def broken(mesh, quality=False):
        raise IndexError("index 7 is out of bounds for axis 0 with size 3")

    monkeypatch.setattr("meshtool.ops.triangulate.triangulate", broken)
    reason = harness.check("triangulate", TRI)
    assert reason.startswith("exception: IndexError: index 7 is out of bounds")
    assert harness.signature(reason) == \
        "exception: IndexError: index N is out of bounds for axis N with size N"
    assert harness.check("triangulate", b"f 1 2 3\n") is None  # an InputError is fine


def test_a_zero_normal_is_a_finding(monkeypatch):
    from meshtool.ops import normals as ops_normals

    real = ops_normals.normals

    def zeroing(*args, **kw):
        out = real(*args, **kw)
        return out.replace(normals=np.zeros_like(out.normals))

    monkeypatch.setattr(ops_normals, "normals", zeroing)
    reason = harness.check("normals", TRI)
    assert reason == ("check failed: normals mode=corner: a written normal is not a finite unit vector "
                      "(lengths [0.0]; largest |coordinate| 1e+00)")
    assert not is_known("normals", reason)  # small coordinates: not the known 1e77 case


def test_a_lossy_round_trip_is_a_finding(monkeypatch):
    from meshtool import Mesh
    from meshtool.obj import writer

    mesh = Mesh.from_polygons(np.eye(3), [[0, 1, 2]])
    harness.round_trip(mesh, "ok")
    named = mesh.replace(group_names=["g\\"], face_group=np.zeros(1, np.int32))
    harness.round_trip(named, "rewritten with a warning, read back as the warning says")
    # the writer as it was before names were made writable: 'g g\' continues onto the face line
    monkeypatch.setattr(writer, "writable_name", lambda name: name)
    lossy = r"x: round trip: .* changes face_start, .*, group_names \(a name ends in '\\'\)$"
    with pytest.raises(harness.Finding, match=lossy):
        harness.round_trip(named, "x")
    mesh = mesh.replace(positions=np.array([[-0.0, 0, 0], [1, 0, 0], [0, 1, 0]]))
    harness.round_trip(mesh, "negative zero survives")


def test_a_differential_mismatch_is_a_finding(monkeypatch):
    from meshtool.errors import InputError

    def other_error(data, source=None):
        raise InputError("something else", source, 1)

    monkeypatch.setattr(harness, "parse_obj_reference", other_error)
    reason = harness.check("reader", b"v 1 2\n")
    assert reason == ("check failed: reader: native vs reference: different errors: "
                      "(1, \"'v' needs 3 coordinates (optionally w, or r g b), has 2 numbers\") "
                      "vs (1, 'something else')")


def test_a_slow_input_is_a_finding(monkeypatch):
    monkeypatch.setattr("meshtool.ops.info.info", lambda mesh: time.sleep(0.3) or {})
    assert harness.check("info", TRI, slow=0.1).startswith("slow: took 0.3")
    assert harness.check("info", TRI, slow=1.0) is None


def test_options_line():
    assert harness.options(b"#! index=single weld=1 junk\nv 1 2 3\n") == {"index": "single", "weld": "1"}
    assert harness.options(b"v 1 2 3\n") == {}
    assert harness.check("convert", b"#! index=soup weld=1 tolerance=x\n" + TRI) is None
