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

.PHONY: bench bench-lammps
bench: $(STAMP)  ## time the core: B1-B4 (the first run settles and caches the bed)
	$(VENV)/bin/crushsim bench --json results/bench/bench.json

bench-lammps: $(STAMP)  ## the same cases side by side with LAMMPS (installed from Debian)
	command -v lmp >/dev/null && command -v mpirun >/dev/null || \
	  (apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y lammps openmpi-bin)
	$(VENV)/bin/crushsim bench --lammps --json results/bench/bench-lammps.json
