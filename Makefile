VENV   ?= .venv
PY     := $(VENV)/bin/python
PYTHON ?= python3
DEMO   ?= demo-out
MESHTOOL := $(VENV)/bin/meshtool
SHELL  := /bin/bash
export NO_MKDOCS_2_WARNING := 1

.PHONY: install build test bench lint fuzz clean docs demo

# A fresh .venv in the repository with meshtool installed editable, plus the dev extra
# (test, lint and docs tools). The package's bytecode is compiled once here: an editable install
# leaves meshtool/ uncompiled, and where PYTHONDONTWRITEBYTECODE is set (as on CI machines) every
# command would otherwise compile its modules from source at each start (~20-30 ms).
define install_venv
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -e '.[dev,dask]'
	$(PY) -m compileall -q meshtool
endef

# The Khronos glTF-Validator (npm package gltf-validator) for tests/test_formats.py, into the
# gitignored .npm-tools/ where npm exists; without it those tests are skipped with a reason.
install:
	$(install_venv)
	if command -v npm >/dev/null; then npm install --prefix .npm-tools gltf-validator; fi

# The environment, made only when it is missing: `make test` or `make demo` on a fresh checkout.
$(MESHTOOL):
	$(install_venv)

# Rebuild the Cython extensions in place after editing a .pyx file.
build:
	$(PY) setup.py build_ext --inplace -q
	$(PY) -m compileall -q meshtool

# The whole suite, including every console example of README.md and docs/, the --help examples
# and the strict docs build (tests/test_docs.py).
test: $(MESHTOOL)
	$(PY) -m pytest

# The documentation site, into site/ (mkdocs.yml; --strict: a warning fails the build).
docs: $(MESHTOOL)
	$(VENV)/bin/mkdocs build --strict

# A real pipeline over the sample meshes: triangulate | normals, then uv-check (report and plot)
# and info (JSON) of each result, into $(DEMO)/. uv-check's verdict is reported, not fatal.
demo: $(MESHTOOL)
	@mkdir -p $(DEMO)
	@set -eo pipefail; for f in data/*.obj; do \
	  n=$$(basename $$f .obj); \
	  echo "== $$f"; \
	  $(MESHTOOL) triangulate $$f | $(MESHTOOL) normals --crease 40 -o $(DEMO)/$$n.obj; \
	  s=0; $(MESHTOOL) uv-check $(DEMO)/$$n.obj --resolution 1024 --plot $(DEMO)/$$n-uv.png \
	    > $(DEMO)/$$n-uv.txt || s=$$?; \
	  if [ $$s -gt 1 ]; then exit $$s; fi; \
	  echo "uv-check: $$(head -1 $(DEMO)/$$n-uv.txt)"; \
	  $(MESHTOOL) info $(DEMO)/$$n.obj --json > $(DEMO)/$$n-info.json; \
	done
	@echo
	@echo "results in $(DEMO)/: NAME.obj (triangulated, with normals), NAME-uv.txt and NAME-uv.png"
	@echo "(the UV report and layout), NAME-info.json (counts and topology), for each data/NAME.obj"

bench:
	$(PY) -m bench

# Coverage-guided fuzzing (atheris): make fuzz FUZZ_SECONDS=600 FUZZ_TARGET=reader
# Targets: all (the time split between them), reader, info, convert, transform, normals, triangulate,
# uv, csg, expr, mix, templates (batch's). Findings go to fuzz/findings/TARGET/ (an input and its reason each).
FUZZ_SECONDS ?= 60
FUZZ_TARGET  ?= all
fuzz:
	nice -n 10 $(PY) -m fuzz.run $(FUZZ_TARGET) --seconds $(FUZZ_SECONDS)

lint:
	$(VENV)/bin/ruff check meshtool tests bench fuzz
	$(VENV)/bin/lint-imports --no-cache

clean:
	rm -rf build meshtool/**/*.so meshtool/**/*.c
