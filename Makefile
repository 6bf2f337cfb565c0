# balance_monitor: `make demo` runs the main job, `make test` the tests; both set up the venv.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
OUT := out
# A second venv with a stock Jazzy user's versions (Python 3.12, numpy 1.26.4, pin 3.8.0 ...).
JAZZY_VENV := .venv-jazzy

ROS_ENV := ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST

.PHONY: venv demo scenarios test test-fast test-jazzy bench docs clean

venv: $(STAMP)

$(STAMP): requirements.txt constraints.txt setup.py setup.cfg
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11) and "balance_monitor needs Python 3.11 or newer (the pinned numpy 2.4 does); $(PYTHON) is " + sys.version.split()[0] + ": make PYTHON=python3.12 ...")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --disable-pip-version-check -r requirements.txt -c constraints.txt
	$(BIN)/pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation --use-pep517 -e .
	touch $@

demo: $(STAMP)
	ROS_DOMAIN_ID=76 $(ROS_ENV) $(BIN)/python -m balance_monitor.tools.demo --out $(OUT)

scenarios: $(STAMP)
	$(BIN)/python -m balance_monitor.tools.scenario_demo --scenarios config/scenarios --out $(OUT)

# Each run takes a DDS domain of its own (test/conftest.py), on localhost only.
test: $(STAMP)
	$(BIN)/python -m pytest -q test

# The core and pipeline tests: no DDS, none of the slow ones.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m 'not ros and not slow' test

# The whole suite in the second venv (built or brought up to date by .ci/jazzy-venv).
test-jazzy:
	bash .ci/jazzy-venv $(JAZZY_VENV)
	$(JAZZY_VENV)/bin/python -m pytest -q test

bench: $(STAMP)
	$(BIN)/balance-monitor bench

docs: $(STAMP)
	$(BIN)/python -m balance_monitor.params.parameter_docs docs/parameters.md

clean:
	rm -rf $(VENV) $(JAZZY_VENV) $(OUT) build install log
