"""lint's configuration schema (every key refuses a wrong type or range with exit 2 naming the file
and the key), the baseline reader and its path rule, the text report's unreadable line, repeated
inputs, SARIF URIs, and MT201 at 1e308."""

import hashlib
import json
import os
import re
import subprocess
import sys
import urllib.parse
from pathlib import Path

import pytest
from click.testing import CliRunner
from conftest import DATA, ROOT, run_meshtool

from meshtool.cli import main
from meshtool.ops import lint as L
from meshtool.ops.lint import schema

LINT = DATA / "lint"
# wrong values (TOML text) for each kind of key, by the start of what the key expects
WRONG = {
    "a number": ['"abc"', "true", "[1]", "{a = 1}", "nan", "inf", "-1"],
    "a whole number": ['"abc"', "1.5", "true", "-5", "[3]"],
    "true or false": ['"yes"', "1", "[true]"],
    "a list of rule codes": ["5", "[5]", "{a = 1}", '"MT9"', "true"],
    "a table": ["5", '"x"', "[1]", "true"],
    "a list of paths": ['"dir"', "5", "[5]", '[""]', "{a = 1}", "true"],
}


def _wrong(key):
    for prefix, values in WRONG.items():
        if key.expected.startswith(prefix):
            return values
    raise AssertionError(f"{key.name}: no wrong values for a key expecting {key.expected!r}")


def _places():
    """(TOML text with a hole {v} for the value, the key path the message must name, Key)."""
    for key in schema.KEYS:
        yield f"[lint]\n{key.name} = {{v}}\n", key.name, key
    for key in schema.UV_KEYS:
        yield f"[lint]\nuv = {{{{ {key.name} = {{v}} }}}}\n", f"uv.{key.name}", key
    for key in schema.PER_PATH_KEYS:
        yield f'[lint.per-path."a/*.obj"]\n{key.name} = {{v}}\n', f'per-path."a/*.obj".{key.name}', key


PLACES = list(_places())


def _hash(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_every_declared_key_refuses_a_wrong_value(tmp_path):
    """Every key of the schema (top level, uv, per-path) with every wrong kind of value: exit 2 and
    `meshtool: error: FILE: [lint] KEY: ...`, for the CLI and for LintConfig.from_bytes."""
    obj = tmp_path / "m.obj"
    obj.write_bytes((LINT / "clean.obj").read_bytes())
    cfg = tmp_path / "meshtool.toml"
    runner = CliRunner()
    checked = 0
    for text, where, key in PLACES:
        for value in _wrong(key):
            toml = text.format(v=value)
            cfg.write_text(toml)
            before = _hash(obj), _hash(cfg)
            result = runner.invoke(main, ["lint", str(obj)])
            prefix = f"meshtool: error: {cfg}: [lint] {where}"
            assert result.exit_code == 2, (toml, result.output)
            assert result.stderr.startswith(prefix) and result.stderr.count("\n") == 1, (toml, result.stderr)
            assert "Traceback" not in result.output and "internal error" not in result.output
            with pytest.raises(L.ConfigError, match=re.escape(f"{cfg}: [lint] {where}")):
                L.LintConfig.from_bytes(toml.encode(), str(cfg))
            assert (_hash(obj), _hash(cfg)) == before
            checked += 1
    assert checked >= 3 * (len(schema.KEYS) + len(schema.UV_KEYS))


@pytest.mark.parametrize("toml, message", [
    ('max-faces = "abc"', '[lint] max-faces: expected a whole number >= 0, got "abc"'),
    ("max-faces = -5", "[lint] max-faces: expected a whole number >= 0, got -5"),
    ('uv = {max-stretch = "x"}', '[lint] uv.max-stretch: expected a number >= 1, got "x"'),
    ("per-file-ignores = 5", "[lint] per-file-ignores: expected a table, got 5"),
    ("extend-select = 5",
     "[lint] extend-select: expected a list of rule codes (or one comma-separated string), got 5"),
    ("per-file-ignores = {'*.obj' = 5}",
     '[lint] per-file-ignores."*.obj": expected a list of rule codes (or one comma-separated string), got 5'),
    ("small-component = 2", "[lint] small-component: expected a number in [0, 1], got 2"),
    ("max-degree = 2", "[lint] max-degree: expected a whole number >= 3, got 2"),
    ("require-normals = 'yes'", '[lint] require-normals: expected true or false, got "yes"'),
    ("severity = {MT301 = 5}", "[lint] severity.MT301: 5 is not one of info, warning, error"),
    ("severity = {MT999 = 'error'}", "[lint] severity: unknown rule code 'MT999'"),
])
def test_issue_reproducers_exit_2_naming_file_and_key(tmp_path, toml, message):
    obj = tmp_path / "m.obj"
    obj.write_bytes((LINT / "clean.obj").read_bytes())
    cfg = tmp_path / "meshtool.toml"
    cfg.write_text(f"[lint]\n{toml}\n")
    before = _hash(obj), _hash(cfg)
    code, out, err = run_meshtool("lint", obj)
    assert (code, out, err) == (2, b"", f"meshtool: error: {cfg}: {message}\n")
    assert (_hash(obj), _hash(cfg)) == before


@pytest.mark.parametrize("data, message", [
    (b"[lint]\nmax-faces = 3 # caf\xe9\n", "not UTF-8 text (byte 0xe9 at offset 26)"),
    (b"lint = 5\n", "[lint]: expected a table, got 5"),
    (b"[tool]\nmeshtool = 3\n", "[tool.meshtool]: expected a table, got 3"),
    (b"a = " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested too deeply to read"),
    (b"[lint\n", "Expected ']' at the end of a table declaration (at line 1, column 6)"),
])
def test_unreadable_config_files(tmp_path, data, message):
    cfg = tmp_path / "cfg.toml"
    cfg.write_bytes(data)
    code, out, err = run_meshtool("lint", LINT / "clean.obj", "--config", cfg)
    assert (code, out, err) == (2, b"", f"meshtool: error: {cfg}: {message}\n")
    assert cfg.read_bytes() == data


def test_good_config_values_are_kept(tmp_path):
    config = L.LintConfig.from_bytes(
        b"[lint]\nmax_faces = 0\nsliver = 1\nzero-area = 0\nuv = {max_stretch = 1.5, udim = true}\n"
        b"severity = {mt301 = 'warning'}\nselect = 'MT3,MT6'\n", str(tmp_path / "meshtool.toml"))
    selected, severity, options = config.resolve("x.obj")
    assert options["max_faces"] == 0 and options["sliver"] == 1 and options["zero_area"] == 0
    assert options["uv"] == {"max_stretch": 1.5, "udim": True}
    assert severity["MT301"] == "warning" and selected == {c for c in L.REGISTRY if c[:3] in ("MT3", "MT6")}


def test_docs_table_lists_every_key():
    text = (ROOT / "docs" / "commands" / "lint.md").read_text()
    for key in schema.KEYS:
        assert f"| `{key.name}` | {key.expected} |" in text, key.name
    for key in schema.UV_KEYS:
        assert f"| `uv.{key.name}` | {key.expected} |" in text, key.name


# ------------------------------------------------------------------------------------- baselines

def _baseline(tmp_path):
    (tmp_path / "m.obj").write_bytes((DATA / "mixed.obj").read_bytes())
    return tmp_path / "m.obj"


def run_in(cwd, *args):
    exe = Path(sys.executable).with_name("meshtool")
    proc = subprocess.run([str(exe), *map(str, args)], cwd=cwd, capture_output=True,
                          env={**os.environ, "COLUMNS": "100"})
    return proc.returncode, proc.stdout.decode(), proc.stderr.decode()


@pytest.mark.parametrize("later", ["./m.obj", "m.obj", "sub/../m.obj", "{tmp}/m.obj"])
def test_baseline_for_m_obj_holds_for_other_spellings(tmp_path, later):
    obj = _baseline(tmp_path)
    (tmp_path / "sub").mkdir()
    code, _, _ = run_in(tmp_path, "lint", "m.obj", "--format", "json", "--max-issues", "0", "-o", "base.json")
    assert code == 1
    before = _hash(obj), _hash(tmp_path / "base.json")
    later = later.format(tmp=tmp_path)
    code, out, err = run_in(tmp_path, "lint", later, "--baseline", "base.json")
    assert (code, out, err) == (0, f"{later}: 0 errors, 0 warnings, 0 info: ok (17 in the baseline)\n", "")
    assert (_hash(obj), _hash(tmp_path / "base.json")) == before


def test_baseline_paths_are_relative_to_the_directory_lint_runs_in(tmp_path):
    """The rule (docs/commands/lint.md): run from elsewhere, `m.obj` names another file."""
    _baseline(tmp_path)
    run_in(tmp_path, "lint", "m.obj", "--format", "json", "--max-issues", "0", "-o", "base.json")
    (tmp_path / "other").mkdir()
    code, out, _ = run_in(tmp_path / "other", "lint", "../m.obj", "--baseline", "../base.json")
    assert code == 1 and out.endswith("../m.obj: 4 errors, 6 warnings, 7 info: FAIL\n")
    assert L.path_key("./a/../m.obj") == L.path_key("m.obj") == os.path.join(os.getcwd(), "m.obj")
    assert L.path_key("<stdin>") == "<stdin>"


@pytest.mark.parametrize("doc, message", [
    ('{"files": [5]}', "files[0]: expected an object, got 5"),
    ('{"files": [{"path": 5}]}', "files[0].path: expected a string, got 5"),
    ('{"files": [{"findings": {"a": 1}}]}', "files[0].findings: expected a list, got a table"),
    ('{"files": [{"findings": [3]}]}', "files[0].findings[0]: expected an object, got 3"),
    ('{"files": [{"findings": [{"fingerprint": [1]}]}]}',
     "files[0].findings[0].fingerprint: expected a string, got a list"),
    ('{"files": [{"findings": [{}]}]}', "files[0].findings[0].fingerprint: expected a string, got null"),
    ("[]", "not a meshtool lint JSON report (no 'files' list)"),
    ('{"files": 1}', "not a meshtool lint JSON report (no 'files' list)"),
    ("[" * 100000 + "]" * 100000, "nested too deeply to read"),
    ("{", "not JSON: Expecting property name enclosed in double quotes: line 1 column 2 (char 1)"),
])
def test_bad_baselines_exit_2_naming_file_and_place(tmp_path, doc, message):
    base = tmp_path / "base.json"
    base.write_text(doc)
    code, out, err = run_meshtool("lint", LINT / "clean.obj", "--baseline", base)
    assert (code, out, err) == (2, b"", f"meshtool: error: {base}: {message}\n")
    assert base.read_text() == doc


def test_baseline_not_utf8_and_missing(tmp_path):
    base = tmp_path / "base.json"
    base.write_bytes(b'{"files": ["\xff"]}')
    code, _, err = run_meshtool("lint", LINT / "clean.obj", "--baseline", base)
    assert (code, err) == (2, f"meshtool: error: {base}: not UTF-8 text (byte 0xff at offset 12)\n")
    code, _, err = run_meshtool("lint", LINT / "clean.obj", "--baseline", tmp_path / "no.json")
    assert (code, err) == (2, f"meshtool: error: {tmp_path / 'no.json'}: No such file or directory\n")


# ------------------------------------------------------------------ said once: errors and inputs

def test_an_unreadable_input_is_said_once(tmp_path):
    """The error is on stderr; the text report does not repeat it (it used to: 'x: unreadable: x: ...')."""
    missing = tmp_path / "no.obj"
    code, out, err = run_meshtool("lint", missing, LINT / "clean.obj")
    assert code == 3
    assert err == f"meshtool: error: {missing}: no such file\n"
    assert out.decode() == (f"{missing}: unreadable: FAIL\n"
                            f"{LINT / 'clean.obj'}: 0 errors, 0 warnings, 0 info: ok\n")
    code, out, _ = run_meshtool("lint", missing, "--format", "json")
    assert json.loads(out)["files"][0]["error"] == f"{missing}: no such file"


def test_an_input_given_twice_is_linted_once(tmp_path):
    obj = tmp_path / "m.obj"
    obj.write_bytes((LINT / "mt401_unused_position.obj").read_bytes())
    code, out, _ = run_in(tmp_path, "lint", "m.obj", "./m.obj", str(obj), "--select", "MT401")
    assert (code, out) == (0, "m.obj:9: MT401 [warning] position 8 is not used\n"
                              "m.obj: 0 errors, 1 warning, 0 info: ok\n")


# ------------------------------------------------------------------------------------------ SARIF

@pytest.mark.parametrize("name", ["my file.obj", "100%.obj", "a:b.obj", "new\nline.obj", "caf\u00e9 #1?.obj"])
def test_sarif_uri_is_percent_encoded_and_round_trips(tmp_path, name):
    for sub in ("sub", "abs"):
        (tmp_path / sub).mkdir()
        (tmp_path / sub / name).write_bytes((LINT / "mt401_unused_position.obj").read_bytes())
    obj = tmp_path / "abs" / name
    code, out, _ = run_in(tmp_path, "lint", f"sub/{name}", str(obj), "--select", "MT401",
                          "--fail-on", "info", "--format", "sarif")
    assert code == 1
    run = json.loads(out)["runs"][0]
    base = run["originalUriBaseIds"]["SRCROOT"]["uri"]
    assert base == tmp_path.as_uri() + "/"
    relative, absolute = (r["locations"][0]["physicalLocation"]["artifactLocation"] for r in run["results"])
    assert relative["uriBaseId"] == "SRCROOT" and "uriBaseId" not in absolute
    for location in (relative, absolute):
        assert re.fullmatch(r"[A-Za-z0-9\-._~/%]+|file:///[A-Za-z0-9\-._~/%]+", location["uri"]), location
    assert urllib.parse.unquote(relative["uri"]) == f"sub/{name}"
    assert urllib.parse.unquote(absolute["uri"]) == f"file://{obj}"
    assert urllib.parse.urljoin(base, relative["uri"]) == absolute["uri"].replace("/abs/", "/sub/")


# ------------------------------------------------------------------------------------ MT201 scale

def test_zero_area_is_relative_at_1e308(tmp_path):
    """At 1e308 the areas overflow in plain coordinates (every face was 'zero area (inf)'); in
    scaled ones only the degenerate face and the one that is tiny for its size are zero-area."""
    obj = tmp_path / "huge.obj"
    obj.write_text("v 0 0 0\nv 1e308 0 0\nv 0 1e308 0\nv 2e307 0 0\nv 1e308 2e296 0\n"
                   "f 1 2 3\nf 1 4 2\nf 1 2 5\n")
    code, out, err = run_meshtool("lint", obj, "--select", "MT201")
    assert (code, err) == (1, "")
    assert out.decode() == (f"{obj}:7: MT201 [error] zero area (0)\n"
                            f"{obj}:8: MT201 [error] zero area (1e+604)\n"
                            f"{obj}: 2 errors, 0 warnings, 0 info: FAIL\n")
    code, out, _ = run_meshtool("lint", obj, "--select", "MT201", "--format", "json")
    assert [f["data"] for f in json.loads(out)["files"][0]["findings"]] == [{"area": 0.0}, {"area": None}]
    # the same mesh at unit scale: the same verdicts (the test is relative to the bbox)
    small = tmp_path / "small.obj"
    small.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0.2 0 0\nv 1 2e-12 0\nf 1 2 3\nf 1 4 2\nf 1 2 5\n")
    code, out, _ = run_meshtool("lint", small, "--select", "MT201")
    lines = out.decode().splitlines()[:-1]
    assert [line.split(": MT201")[0] for line in lines] == [f"{small}:7", f"{small}:8"]


def test_scaled_face_areas_is_the_plain_one_at_ordinary_scales():
    import numpy as np

    import meshtool
    from meshtool.core.geometry import face_areas, scaled_face_areas

    mesh = meshtool.read_obj(DATA / "sphere.obj")
    areas, k = scaled_face_areas(mesh)
    assert k == 0 and areas.tobytes() == face_areas(mesh).tobytes()
    big = mesh.replace(positions=mesh.positions * 2.0 ** 600)
    areas, k = scaled_face_areas(big)
    assert k == 601 and np.array_equal(np.ldexp(areas, 2 * k - 1200), face_areas(mesh))
