"""The Khronos glTF-Validator, for the glTF tests (test_formats.py, test_gltf_materials.py).

    VALIDATOR                       npm-tools/node_modules/gltf-validator (make install with npm)
    validate(path) -> issues dict   its report's `issues` (numErrors, numWarnings, messages, ...);
                                    the test is skipped when node or the validator is missing
"""

from __future__ import annotations

import json
import shutil
import subprocess

import pytest
from conftest import ROOT

VALIDATOR = ROOT / "npm-tools" / "node_modules" / "gltf-validator"


def validate(path):
    """The validator's issues for the .glb/.gltf file `path` (its external buffers and images are
    read relative to the file, as a viewer would)."""
    if shutil.which("node") is None or not VALIDATOR.exists():
        pytest.skip("the glTF-Validator is not installed (make install with npm: npm-tools/)")
    script = ("const v=require(process.argv[1]);const fs=require('fs');const p=require('path');"
              "const dir=p.dirname(process.argv[2]);"
              "const ext=(u)=>new Promise((ok,no)=>{try{ok(new Uint8Array(fs.readFileSync("
              "p.join(dir,decodeURIComponent(u)))))}catch(e){no(e)}});"
              "v.validateBytes(new Uint8Array(fs.readFileSync(process.argv[2])),"
              "{externalResourceFunction:ext})"
              ".then(r=>console.log(JSON.stringify(r.issues))).catch(e=>{console.error(e);process.exit(2)});")
    out = subprocess.run(["node", "-e", script, str(VALIDATOR), str(path)], capture_output=True, check=True)
    return json.loads(out.stdout)
