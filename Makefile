# msk-opt: set up with `make install`, test with `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: install lock browser run test test-fast lint typecheck contracts unit unit-fast bench validate clean

install: $(STAMP)

# constraints.txt pins every dependency to the set the suite last passed with
# (docs/decisions/0043-pinned-dependencies.md); `make lock` moves it to today's releases.
$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[dev]'
	$(PY) -c "from msk_model import native; print('compiled core:', native.build())"
	touch $(STAMP)

lock:
	rm -rf .venv-lock
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet --upgrade pip
	.venv-lock/bin/python -m pip install --quiet -e '.[dev]'
	{ sed -n '/^#/p' constraints.txt; .venv-lock/bin/python -m pip freeze --exclude-editable; } > constraints.lock
	mv constraints.lock constraints.txt
	rm -rf .venv-lock
	@echo "constraints.txt moved to today's releases: run make test before committing it"

# Debian's Chromium for the dashboard tests (Playwright drives it; browser downloads fail here).
browser:
	@command -v chromium >/dev/null || { \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && apt-get install -y -qq chromium; \
	  else sudo apt-get update -qq && sudo apt-get install -y -qq chromium; fi; }

# The main job: the API, the dashboard and an in-process job runner on one port.
run: install
	$(VENV)/bin/msk serve --data-dir data

lint: install
	$(VENV)/bin/ruff check model services worker api web cli pyapi tests tools $(wildcard benchmarks)
	$(PY) tools/size_report.py --check --top 0
	$(PY) tools/js_size_report.py --check --top 0

typecheck: install
	$(VENV)/bin/mypy

contracts: install
	$(VENV)/bin/lint-imports

unit: install browser
	$(VENV)/bin/pytest -q

test: lint typecheck contracts unit

# The loop while working (under 2 minutes on 2 cores): the checks, then the model,
# services and worker unit tests that are not marked slow. Needs no broker or browser.
FAST_TESTS := tests/model tests/services tests/worker/test_units.py
unit-fast: install
	$(VENV)/bin/pytest -q -m "not slow" $(FAST_TESTS)

test-fast: lint typecheck contracts unit-fast

bench: install
	$(VENV)/bin/msk bench sim --json

# Optional: regenerate committed reference data with OpenSim (needs ../shared).
validate: install
	$(PY) -m pip install --quiet opensim
	$(PY) tools/gait2392_reference.py

clean:
	rm -rf $(VENV) model/msk_model/_build .mypy_cache .ruff_cache .pytest_cache
