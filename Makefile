VENV   ?= .venv
PY     := $(VENV)/bin/python
PYTHON ?= python3

.PHONY: install build test bench lint clean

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

lint:
	$(VENV)/bin/ruff check meshtool tests bench

clean:
	rm -rf build meshtool/**/*.so meshtool/**/*.c
