# crushsim: every target sets itself up (a virtual environment in .venv, the package in it).
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# numba's compiled kernels are cached here and reused by every later process
export NUMBA_CACHE_DIR := $(CURDIR)/.numba_cache

.PHONY: run test validate coverage clean all report

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

run: $(STAMP)  ## the crushable oedometer and its unbreakable twin: results/*.h5 and PNGs
	$(VENV)/bin/crushsim run scenarios/oedometer.toml --twins --overwrite

# tests run on every core (pytest-xdist), a test file per worker so that its fixtures are built once
PYTEST := $(PY) -m pytest -q -n auto --dist loadfile

test: $(STAMP)  ## the fast tests: unit, physics, the smoke run of every scenario, one resume case
	$(PYTEST)

validate: $(STAMP)  ## every test, the whole (shrunk) studies of tests/studies included
	@$(MAKE) --no-print-directory browser >/dev/null 2>&1 || \
	  echo "no Chromium (make browser failed): the report page's browser test is skipped"
	$(PYTEST) -m "slow or not slow"

# the kernels interpreted (numba's JIT off), so that coverage sees their lines
COVERAGE_MIN := 90
coverage: $(STAMP)  ## line coverage of crushsim/kernels by the `kernels` tests, JIT off
	NUMBA_DISABLE_JIT=1 $(PY) -m coverage run --source=crushsim/kernels -m pytest -q -p no:xdist -m kernels
	$(PY) -m coverage report --show-missing --fail-under=$(COVERAGE_MIN)

clean:
	rm -rf results .numba_cache .pytest_cache .hypothesis .coverage htmlcov *.egg-info
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

.PHONY: bench bench-lammps
bench: $(STAMP)  ## time the core: B1-B4 (the first run settles and caches the bed)
	$(VENV)/bin/crushsim bench --json results/bench/bench.json

bench-lammps: $(STAMP)  ## the same cases side by side with LAMMPS (installed from Debian)
	command -v lmp >/dev/null && command -v mpirun >/dev/null || \
	  (apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y lammps openmpi-bin)
	$(VENV)/bin/crushsim bench --lammps --repeats 5 --json results/bench/bench-lammps.json

# the report page's headless-browser test (tests/unit/test_report_page.py) is skipped without it
.PHONY: browser
browser:  ## Chromium from Debian, for the report page's browser test
	command -v chromium >/dev/null || \
	  (apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y chromium)

# --- every study, crushable and unbreakable: `make -j2 all` runs two at a time -------------------
# Each scenario's sample is recorded once; its two twins are separate targets that start from it.
# A stamp in $(RESULTS)/.done marks a finished run. A run stopped midway (Ctrl-C, a kill) goes
# on from its last checkpoint at the next `make all`; one that cannot (stopped before its first
# checkpoint, or its scenario file changed) starts again.
RESULTS ?= results/all
# numba threads per run: -j jobs times THREADS should not exceed the cores
THREADS ?= 1
STUDIES := $(basename $(notdir $(wildcard scenarios/*.toml)))
# The twins by their measured run time, longest first (docs/studies.md, session 12's batch):
# make -j starts them in this order as job slots free, so that the short ones fill the end. A
# twin not named here (a new scenario's) starts after these.
LONGEST := pile.crushable ring_shear_150kN.crushable ring_shear.crushable footing.crushable \
	ballast.crushable pile.unbreakable biaxial_1000kPa.crushable pavement.crushable \
	biaxial_500kPa.crushable footing.unbreakable pavement.unbreakable ballast.unbreakable \
	simple_shear.crushable oedometer.crushable
TWINS := $(foreach s,$(STUDIES),$(s).crushable $(s).unbreakable)
# a scenario that starts from another's sample (its file says so)
SAMPLE_OF_ring_shear_150kN := ring_shear
SAMPLE_OF = $(or $(SAMPLE_OF_$(1)),$(1))
CRUSHSIM := NUMBA_NUM_THREADS=$(THREADS) $(VENV)/bin/crushsim
# $(call resume_or_run,ARGS): exit status 2 of --resume means it cannot resume; status 3 is a
# run that went unstable: it is over and its file says why (its /run status), so the batch
# goes on with the other studies
resume_or_run = $(CRUSHSIM) run $(1) --quiet --resume; s=$$?; \
	if [ $$s -eq 2 ]; then $(CRUSHSIM) run $(1) --quiet --overwrite; s=$$?; fi; \
	if [ $$s -eq 3 ]; then echo "make: that run went unstable; its file says why"; s=0; fi; \
	exit $$s

# Two passes: every sample first (the footing's and the pile's, the longest, first), then every
# twin, the longest first. make -j starts what is ready in the order of its goals as job slots
# free, but reaches a target whose prerequisite was still running only on its next pass over
# the goals: in one pass, a long twin would wait for every other study's sample to be started.
# With the samples recorded, every twin is ready and they start longest first.
.PHONY: samples twins
all: | $(STAMP)
	+@$(MAKE) --no-print-directory samples
	+@$(MAKE) --no-print-directory twins
samples: $(foreach s,footing pile pavement ballast $(STUDIES),\
	$(RESULTS)/$(call SAMPLE_OF,$(s))_sample.h5)
twins: $(addprefix $(RESULTS)/.done/,$(LONGEST) $(filter-out $(LONGEST),$(TWINS)))

$(RESULTS)/%_sample.h5: scenarios/%.toml | $(STAMP)
	$(CRUSHSIM) sample $< --output $@ --overwrite --quiet

.SECONDEXPANSION:
$(RESULTS)/.done/%.crushable: scenarios/%.toml $(RESULTS)/$$(call SAMPLE_OF,$$*)_sample.h5
	$(call resume_or_run,$< --sample $(word 2,$^) --output $(RESULTS)/$*.h5)
	mkdir -p $(@D) && touch $@

$(RESULTS)/.done/%.unbreakable: scenarios/%.toml $(RESULTS)/$$(call SAMPLE_OF,$$*)_sample.h5
	$(call resume_or_run,$< --unbreakable --sample $(word 2,$^) --output $(RESULTS)/$*_unbreakable.h5)
	mkdir -p $(@D) && touch $@

.PRECIOUS: $(RESULTS)/%_sample.h5

# --- ensembles of the laboratory studies: `make ensembles`, then `make report` shows them ---------
# Samples per study. These counts took 2 h 23 min of wall time on this 2-core machine
# (docs/ensembles.md, 2026-12-16), beside other runs on the same cores. Per member (a sample
# and both twins, one core): oedometer 17 s, direct shear 32 s and 45 s at 1.6e4 and 3e4 N,
# biaxial 92, 297 and 404 s at 1e5, 5e5 and 10e5 Pa, isotropic 49 s, ring shear 1,300 s.
# The biaxial tests at 5e5 and 10e5 Pa and the ring shear alone need more than an hour at 6
# samples, the fewest at which the paired test can resolve an effect: "about an hour" waits
# for cheaper crushed beds (a larger timestep after breaks).
ENSEMBLE_SAMPLES := oedometer:24 direct_shear:16 direct_shear_high:16 biaxial_100kPa:8 \
	biaxial_500kPa:8 biaxial_1000kPa:8 biaxial_isotropic:8 ring_shear:6
WORKERS ?= 2
.PHONY: ensembles
ensembles: $(STAMP)  ## every laboratory study as an ensemble, into $(RESULTS)/ensembles/<name>
	$(foreach e,$(ENSEMBLE_SAMPLES),$(CRUSHSIM) ensemble scenarios/$(word 1,$(subst :, ,$(e))).toml \
	  --samples $(word 2,$(subst :, ,$(e))) --workers $(WORKERS) \
	  --out $(RESULTS)/ensembles/$(word 1,$(subst :, ,$(e))) &&) true

# one study's ensemble, the field studies' way: make ensemble-ballast SAMPLES=4, on a Dask
# cluster with SCHEDULER=tcp://host:8786 (then WORKERS is the cluster's business)
SAMPLES ?= 4
ensemble-%: scenarios/%.toml | $(STAMP)  ## one study's ensemble: make ensemble-ballast SAMPLES=4
	$(CRUSHSIM) ensemble $< --samples $(SAMPLES) \
	  $(if $(SCHEDULER),--scheduler $(SCHEDULER),--workers $(WORKERS)) \
	  --out $(RESULTS)/ensembles/$*

report: $(STAMP)  ## the eight studies in one document, from whatever runs $(RESULTS) holds
	$(VENV)/bin/crushsim report $(RESULTS)
