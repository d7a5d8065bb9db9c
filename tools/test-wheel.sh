#!/usr/bin/env bash
# tools/test-wheel.sh UV PYTHON ENV (make test-wheel, after make build)
#
# The wheel in dist/ as a user gets it: installed without -e into ENV, a fresh environment, with
# the lock's versions of its dependencies; `meshtool --version` and `meshtool info` run there on a
# sample; then the test suite runs against that installed package from a copy of the tests, data
# and docs in a temporary directory outside the checkout, where no meshtool/ source is beside them
# (so every import, compiled module included, comes from the wheel).
set -euo pipefail
uv=$1 python=$2 env=$3
root=$PWD
wheel=$(ls dist/meshtool-*.whl)
rm -rf "$env"
"$uv" venv -q --python "$python" "$env"
py="$root/$env/bin/python"
"$uv" export -q --frozen --no-hashes --extra dev --extra dask --no-emit-project -o "$env/constraints.txt"
"$uv" pip install -q --python "$py" -c "$env/constraints.txt" "$wheel[dev,dask]"
stage=$(mktemp -d)
trap 'rm -rf "$stage"' EXIT
cp -r tests data docs fuzz bench README.md mkdocs.yml pyproject.toml "$stage"/
mkdir -p "$stage/npm-tools"
[ -d npm-tools/node_modules ] && ln -s "$root/npm-tools/node_modules" "$stage/npm-tools/node_modules"
cd "$stage"
echo "== $wheel in $env"
"$root/$env/bin/meshtool" --version
"$root/$env/bin/meshtool" info data/cube.obj
"$py" - <<'PY'
import importlib, sys
from pathlib import Path
import meshtool
where = Path(meshtool.__file__).resolve()
assert where.is_relative_to(Path(sys.prefix).resolve()), f"meshtool imported from {where}"
native = importlib.import_module("meshtool.obj._native")
assert Path(native.__file__).resolve().is_relative_to(Path(sys.prefix).resolve()), native.__file__
sources = sorted(p.name for p in where.parent.rglob("*") if p.suffix in (".pyx", ".pxi", ".pxd", ".c"))
assert not sources, f"the wheel ships sources: {sources[:5]}"
print(f"meshtool from {where.parent}; compiled modules from the wheel ({Path(native.__file__).name})")
PY
echo "== the test suite against the installed wheel (in $stage)"
"$py" -m pytest -p no:cacheprovider --import-mode=importlib
