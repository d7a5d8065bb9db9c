VENV   ?= .venv
PY     := $(VENV)/bin/python
PYTHON ?= python3

.PHONY: install build test bench lint fuzz clean

# A fresh .venv in the repository with meshtool installed editable, plus the dev extra.
install:
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -e '.[dev]'

# Rebuild the Cython extensions in place after editing a .pyx file.
build:
	$(PY) setup.py build_ext --inplace -q

test:
	$(PY) -m pytest

bench:
	$(PY) -m bench

# Coverage-guided fuzzing (atheris): make fuzz FUZZ_SECONDS=600 FUZZ_TARGET=reader
# Targets: all (the time split between them), reader, info, convert, transform, normals, triangulate,
# uv, csg, expr, mix. Findings go to fuzz/findings/TARGET/ (an input and its reason each).
FUZZ_SECONDS ?= 60
FUZZ_TARGET  ?= all
fuzz:
	nice -n 10 $(PY) -m fuzz.run $(FUZZ_TARGET) --seconds $(FUZZ_SECONDS)

lint:
	$(VENV)/bin/ruff check meshtool tests bench

clean:
	rm -rf build meshtool/**/*.so meshtool/**/*.c
