# msk-opt: set up with `make install`, test with `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install run test lint typecheck contracts unit bench validate clean

install: $(STAMP)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev]'
	$(PY) -c "from msk_model import native; print('compiled core:', native.build())"
	touch $(STAMP)

# The main job: solve the paper's problem on this machine (progress on stderr).
run: install
	$(VENV)/bin/msk solve examples/paper-squat-jump.json --out runs/paper-squat-jump

lint: install
	$(VENV)/bin/ruff check model services worker api cli tests tools $(wildcard benchmarks)

typecheck: install
	$(VENV)/bin/mypy

contracts: install
	$(VENV)/bin/lint-imports

unit: install
	$(VENV)/bin/pytest -q

test: lint typecheck contracts unit

bench: install
	$(VENV)/bin/msk bench sim --json

# Optional: regenerate committed reference data with OpenSim (needs ../shared).
validate: install
	$(PY) -m pip install --quiet opensim
	$(PY) tools/gait2392_reference.py

clean:
	rm -rf $(VENV) model/msk_model/_build .mypy_cache .ruff_cache .pytest_cache
