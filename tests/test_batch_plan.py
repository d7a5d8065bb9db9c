"""meshtool batch's command line checked once, before any item runs (meshtool.batch.plan); item
output passed through and failures named; --resume keyed on the command line; a non-UTF-8 file
name; an interrupted batch leaves no temporary file. Every refusal is exit 2 with every file in
the test's directory byte-identical and nothing new written."""

from __future__ import annotations

import glob
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from conftest import DATA, run_meshtool
from helpers_outputs import run_in, tree_hashes


@pytest.fixture
def twins(tmp_path):
    """in/a/x.obj and in/b/x.obj: one name in two directories."""
    for d in ("a", "b"):
        (tmp_path / "in" / d).mkdir(parents=True)
        shutil.copy(DATA / "cube.obj", tmp_path / "in" / d / "x.obj")
    return tmp_path


def _refused(cwd, *args, message: str):
    before = tree_hashes(cwd)
    code, out, err = run_in(cwd, "batch", *args)
    assert (code, out) == (2, b""), err
    assert f"Error: {message}" in err, err
    assert "bad_input" not in err and "batch:" not in err   # no item ran
    assert tree_hashes(cwd) == before
    return err


def test_two_items_mapped_to_one_file(twins):
    _refused(twins, "in", "--out", "out/{name}", "--", "convert",
             message="--out 'out/{name}' maps in/a/x.obj and in/b/x.obj to one file, out/x.obj")
    assert not (twins / "out").exists()


def test_unknown_placeholder(twins):
    _refused(twins, "in", "--out", "out/{foo}", "--", "convert",
             message="Invalid value for '--out': 'out/{foo}': unknown placeholder {foo} (known: {path}, "
                     "{name}, {stem}, {dir}, {relpath})")
    _refused(twins, "in", "--", "convert", "-o", "out/{Stem}.obj",
             message="the command's argument 'out/{Stem}.obj': unknown placeholder {Stem}")
    assert not (twins / "out").exists()


def test_an_item_output_without_placeholder(twins):
    _refused(twins, "in", "--", "render", "-o", "same.png",
             message="-o 'same.png' has no placeholder: all 2 items would write same.png")
    _refused(twins, "in", "--out", "out/{relpath}", "--", "convert", "--summary-json", "s.json",
             message="--summary-json 's.json' has no placeholder: all 2 items would write s.json")
    # one item may: it writes one file
    code, _, err = run_in(twins, "batch", "in/a/x.obj", "--progress", "none", "--", "render", "-o",
                          "same.png", "--size", "8,8")
    assert code == 0 and (twins / "same.png").read_bytes()[:4] == b"\x89PNG", err


def test_an_item_output_over_an_input(twins):
    _refused(twins, "in", "--out", "{path}", "--", "convert",
             message="`meshtool convert '{path}' -o '{path}'`: Invalid value for '-o' / '--output': "
                     "{path} is the input {path}: it would be overwritten")
    _refused(twins, "in", "--out", "in/b/{name}", "--", "convert",
             message="in/b/x.obj (--out 'in/b/{name}' of in/a/x.obj) is the input in/b/x.obj: it would be "
                     "overwritten")
    _refused(twins, "in/a/x.obj", "--junit", "j.xml", "--", "lint", "--format", "junit", "-o", "./j.xml",
             message="./j.xml (-o './j.xml' of in/a/x.obj) is the --junit file: it would be overwritten")


def test_the_report_is_not_an_item_and_the_output_given_once(twins):
    (twins / "in" / "a" / "r.jsonl").write_text("{}\n")
    _refused(twins, "in", "--pattern", "*", "--report", "in/a/r.jsonl", "--", "info",
             message="Invalid value for '--report': in/a/r.jsonl is the input in/a/r.jsonl: it would be "
                     "overwritten")
    _refused(twins, "in", "--out", "o/{relpath}", "--", "convert", "-o", "x.obj",
             message="Invalid value for '--out': the command has its own -o: give the output once")


def test_the_command_line_is_checked_once(twins):
    _refused(twins, "in", "--", "nosuchcmd", message="no such command 'nosuchcmd' (after `--`: one of info, ")
    _refused(twins, "in", "--", "info", "--bogus", message="`meshtool info --bogus '{path}'`: No such option "
             "'--bogus'.")
    _refused(twins, "in", "--out", "o/{stem}.txt", "--", "info",
             message="Invalid value for '--out': `meshtool info` writes no file with -o (it prints its "
                     "report: --report or --junit keep it)")
    _refused(twins, "in", "--", "render", "{path}", "-o", "out/{stem}.jpg",
             message="`meshtool render '{path}' -o 'out/{stem}.jpg'`: Invalid value for '-o' / '--output': "
                     "out/{stem}.jpg: a .jpg name for a PNG")
    _refused(twins, "in", "--", "info", "--help",
             message="`meshtool info --help '{path}'`: run `meshtool info --help` on its own")
    assert not (twins / "o").exists() and not (twins / "out").exists()


def test_item_output_is_passed_through_in_item_order(tmp_path):
    """The first --help example: every item's JSON on stdout, in item order."""
    code, out, err = run_meshtool("batch", DATA / "sphere.obj", DATA / "cube.obj", DATA / "mixed.obj",
                                  "--jobs", "2", "--progress", "none", "--", "info", "--json")
    assert code == 0, err
    decoder, text, reports = json.JSONDecoder(), out.decode(), []
    while text.strip():
        report, end = decoder.raw_decode(text.lstrip())
        reports.append(report)
        text = text.lstrip()[end:]
    assert [Path(r["path"]).name for r in reports] == ["sphere.obj", "cube.obj", "mixed.obj"]
    assert reports[1]["faces"] == 6 and reports[1]["topology"]["volume"] == 8.0


def test_failed_items_are_named_with_their_first_error(tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    code, out, err = run_meshtool("batch", DATA / "cube.obj", bad, DATA / "bad" / "index_zero.obj",
                                  "--progress", "none", "--", "info")
    assert code == 3
    assert out.decode().startswith(f"{DATA / 'cube.obj'}\n  positions 8,")
    lines = [ln for ln in err.splitlines() if ln.startswith("batch: bad_input")]
    assert lines == [
        f"batch: bad_input: {bad}: {bad}:2: position index 2 out of range (file has 1 positions)",
        f"batch: bad_input: {DATA / 'bad' / 'index_zero.obj'}: {DATA / 'bad' / 'index_zero.obj'}:4: position "
        "index 0 is not valid (OBJ indices start at 1)"]
    assert "batch: 1 ok, 0 check_failed, 2 bad_input, 0 timeout, 0 crashed" in err


def test_resume_is_keyed_on_the_command_line(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    for name in ("cube.obj", "mixed.obj"):
        shutil.copy(DATA / name, src / name)
    common = ("batch", src, "--out", f"{tmp_path}/out/{{relpath}}", "--report", tmp_path / "r.jsonl",
              "--progress", "none")
    code, _, err = run_meshtool(*common, "--", "normals")
    assert code == 0 and "batch: 2 ok," in err
    code, _, err = run_meshtool(*common, "--resume", "--", "triangulate")
    assert code == 0 and "batch: 2 ok," in err and "skipped" not in err
    alone = tmp_path / "alone.obj"
    run_meshtool("triangulate", src / "cube.obj", "-o", alone, check=True)
    assert (tmp_path / "out" / "cube.obj").read_bytes() == alone.read_bytes()   # not the stale normals
    code, _, err = run_meshtool(*common, "--resume", "--", "triangulate")
    assert code == 0 and "batch: 0 ok, 0 check_failed, 0 bad_input, 0 timeout, 0 crashed, 2 skipped" in err


def test_a_file_name_that_is_not_utf8(tmp_path):
    src = tmp_path / "in"
    src.mkdir()
    cafe = os.path.join(os.fsencode(src), b"caf\xe9.obj")
    shutil.copy(DATA / "cube.obj", cafe)
    shutil.copy(DATA / "sphere.obj", src / "sphere.obj")
    junit = tmp_path / "j.xml"
    code, out, err = run_meshtool("batch", src, "--junit", junit, "--progress", "none", "--", "info")
    assert code == 0, err
    assert "batch: 2 ok, 0 check_failed, 0 bad_input, 0 timeout, 0 crashed" in err
    suite = ET.parse(junit).getroot().find("testsuite")
    assert (suite.get("tests"), suite.get("errors"), suite.get("failures")) == ("2", "0", "0")
    assert sorted(Path(c.get("name")).name for c in suite) == ["caf\ufffd.obj", "sphere.obj"]
    assert f"{src}/caf\ufffd.obj\n  positions 8, texcoords 18".encode() in out
    # without --junit too, as `meshtool info` alone is
    code_alone, _, _ = run_meshtool("info", os.fsdecode(cafe))
    code, _, err = run_meshtool("batch", os.fsdecode(cafe), "--progress", "none", "--", "info")
    assert (code_alone, code) == (0, 0) and "batch: 1 ok," in err


def _grids(directory: Path, count: int, n: int) -> None:
    """count n x n triangle grids (~ n * n * 70 bytes of OBJ each)."""
    directory.mkdir()
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0), indexing="ij")
    i = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()
    faces = np.concatenate([np.column_stack([i, i + n + 1, i + 1]),
                            np.column_stack([i + 1, i + n + 1, i + n + 2])])
    for k in range(count):
        positions = np.column_stack([x.ravel(), y.ravel(), np.sin(x.ravel() * 0.1 + k)])
        text = "".join(f"v {a:.6f} {b:.6f} {c:.6f}\n" for a, b, c in positions)
        text += "".join(f"f {a} {b} {c}\n" for a, b, c in faces + 1)
        (directory / f"m{k}.obj").write_text(text)


def _meshtool():
    exe = Path(sys.executable).with_name("meshtool")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "meshtool"]


def test_an_interrupted_batch_leaves_no_temporary_file(tmp_path):
    """INT, TERM and HUP while items write 5 MB outputs, sent to the batch alone (kill PID) and to
    its process group (as a terminal sends Ctrl-C or a hang-up: the workers get it too): the
    workers' temporary files go with them, whatever each was doing."""
    _grids(tmp_path / "in", 3, 260)
    out = tmp_path / "out"
    interrupted = 0
    for group, sig in [(g, s) for g in (False, True) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)]:
        shutil.rmtree(out, ignore_errors=True)
        proc = subprocess.Popen([*_meshtool(), "batch", tmp_path / "in", "--jobs", "2", "--out",
                                 f"{out}/{{name}}", "--progress", "none", "--", "normals"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and proc.poll() is None \
                and not glob.glob(str(out / ".meshtool-*.tmp")):
            time.sleep(0.002)
        seen = bool(glob.glob(str(out / ".meshtool-*.tmp")))
        os.killpg(proc.pid, sig) if group else proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        assert glob.glob(str(out / ".meshtool-*.tmp")) == [], (sig, err)
        if seen and proc.returncode == 128 + sig:
            interrupted += 1
            assert err.decode().splitlines()[-1] in ("meshtool: error: interrupted",
                                                      f"meshtool: error: terminated by {sig.name}")
        for done in out.glob("*.obj"):   # an item that finished before the signal is whole
            assert done.read_bytes().endswith(b"\n") and done.stat().st_size > 1_000_000
    assert interrupted >= 4   # most runs were caught writing


# ------------------------------------------------------------------ the templates fuzz target
def test_templates_fuzz_target_catches_a_render_that_expands_twice(monkeypatch):
    """fuzz/templates.py renders the templates apart from meshtool.batch.items: the old render
    (str.replace per placeholder) expanded a {name} inside an item's path again."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from fuzz import harness
    from fuzz.templates import SEEDS
    from meshtool.batch import items

    assert {name: harness.check("templates", data) for name, data in SEEDS.items()} == dict.fromkeys(SEEDS)

    def render_twice(text, item):
        for key, value in item.fields().items():
            text = text.replace(key, value)
        return text

    monkeypatch.setattr(items, "render", render_twice)
    assert harness.check("templates", SEEDS["braces"]) == (
        "check failed: templates: ['convert'] --out 'out/{path}' for 'a/{name}.obj' gives ['convert', "
        "'a/{name}.obj', '-o', 'out/a/{name}.obj.obj'], expected ['convert', 'a/{name}.obj', '-o', "
        "'out/a/{name}.obj']")


def test_templates_fuzz_target_catches_an_accepted_collision(monkeypatch):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
    from fuzz import harness
    from fuzz.templates import SEEDS
    from meshtool.batch import plan

    monkeypatch.setattr(plan, "check_items", lambda *a: None)   # a plan that forgot to compare items
    assert harness.check("templates", SEEDS["twins"]) == (
        "check failed: templates: accepted ['convert'] --out 'out/{name}': 'in/a/x.obj' and 'in/b/x.obj' "
        "both write 'out/x.obj'")


def test_short_templates_fuzz_pass(tmp_path):
    pytest.importorskip("atheris")
    root = Path(__file__).resolve().parent.parent
    proc = subprocess.run([sys.executable, "-m", "fuzz.run", "templates", "--runs", "3000", "--seed", "1",
                           "--corpus", str(tmp_path / "corpus"), "--findings", str(tmp_path / "findings")],
                          cwd=root, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(root)})
    row = next(line.split() for line in proc.stdout.splitlines() if line.startswith("templates "))
    assert (proc.returncode, int(row[1]), row[-4:]) == (0, 3000, ["0", "new,", "0", "known"]), proc.stdout


def test_big_item_output_is_named_not_cut(tmp_path):
    code, out, err = run_meshtool("batch", DATA / "sphere.obj", DATA / "cube.obj", "--progress", "none", "-q",
                                  "--", "convert")
    alone = run_meshtool("convert", DATA / "cube.obj", check=True)[1]
    assert (code, out) == (0, alone)   # the cube's OBJ whole; nothing of the sphere's
    assert err == (f"batch: {DATA / 'sphere.obj'}: 79436 bytes of standard output, not kept (more than "
                   "65536): not shown (write it to a file with -o or --out)\n")


def test_failures_named_are_the_first_hundred_in_item_order():
    from meshtool.batch.report import Passthrough

    names = Passthrough()
    for i in [*range(150, 0, -1), 0]:
        names.add(i, {"path": f"m{i}.obj", "status": "bad_input", "output": "",
                      "error": f"meshtool: error: m{i}.obj:1: bad\nmore"})
    lines = names.notes()
    assert lines[:2] == ["batch: bad_input: m0.obj: m0.obj:1: bad", "batch: bad_input: m1.obj: m1.obj:1: bad"]
    assert lines[99] == "batch: bad_input: m99.obj: m99.obj:1: bad"
    assert lines[100:] == ["batch: ... and 51 more (--report lists every item)"]


def test_checked_before_a_cluster_starts_and_in_the_python_api(twins):
    start = time.monotonic()
    _refused(twins, "in", "--scheduler", "local", "--out", "out/{name}", "--", "convert",
             message="--out 'out/{name}' maps in/a/x.obj and in/b/x.obj to one file, out/x.obj")
    assert time.monotonic() - start < 20   # no LocalCluster was started for it
    import click

    from meshtool.batch import run_batch

    with pytest.raises(click.UsageError, match="maps .*x.obj and .*x.obj to one file"):
        run_batch([str(twins / "in")], ["convert"], out=str(twins / "out" / "{name}"), progress="none")
    assert not (twins / "out").exists()


def test_an_item_that_changes_the_shape_of_its_command_line(tmp_path):
    """Found by the templates fuzz target: a placeholder that is empty for an item turns `-o{stem}`
    into `-o`, which takes the next argument as its file (another item's input); a value that
    starts with '-' is an option. Both are refused up front."""
    import click

    from meshtool.batch.items import Item
    from meshtool.batch.plan import check_command_line

    with pytest.raises(click.UsageError, match=r"'-o\{stem\}': \{stem\} is empty for /"):
        check_command_line(["lint", "-o{stem}", "3"], [Item("/", "/"), Item("e", "e")])
    (tmp_path / "in").mkdir()
    shutil.copy(DATA / "cube.obj", tmp_path / "in" / "-x.obj")
    before = tree_hashes(tmp_path)
    code, out, err = run_in(tmp_path, "batch", "in", "--", "info", "{name}")
    assert (code, out) == (2, b"")
    assert "Error: '{name}' is '-x.obj' for in/-x.obj: an option, not a file name" in err
    (tmp_path / "list.txt").write_text("-x.obj\n")
    before = tree_hashes(tmp_path)
    code, out, err = run_in(tmp_path / "in", "batch", "--from-list", "../list.txt", "--", "info")
    assert (code, out) == (2, b"")
    assert "Error: the input -x.obj would be read as an option: give it as ./-x.obj" in err
    assert tree_hashes(tmp_path) == before
    code, _, err = run_in(tmp_path / "in", "batch", "./-x.obj", "--progress", "none", "--", "info")
    assert code == 0 and "batch: 1 ok," in err
