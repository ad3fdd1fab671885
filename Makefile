# crushsim: every target sets itself up (a virtual environment in .venv, the package in it).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# numba's compiled kernels are cached here and reused by every later process
export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache

.PHONY: run test validate clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

run: $(STAMP)  ## the crushable oedometer and its unbreakable twin: results/*.h5 and PNGs
	$(VENV)/bin/crushsim run scenarios/oedometer.toml --twins --overwrite

test: $(STAMP)  ## the fast test suite
	$(PY) -m pytest -q

validate: $(STAMP)  ## the long physics checks
	$(PY) -m pytest -q -m slow

clean:
	rm -rf results .numba_cache .pytest_cache .hypothesis *.egg-info
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
