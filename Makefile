# balance_monitor: `make demo` runs the main job, `make test` the tests; both set up the venv.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
OUT := out

ROS_ENV := ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST

.PHONY: venv demo scenarios test bench docs clean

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

test: $(STAMP)
	ROS_DOMAIN_ID=77 $(ROS_ENV) $(BIN)/python -m pytest -q test

bench: $(STAMP)
	$(BIN)/balance-monitor bench

docs: $(STAMP)
	$(BIN)/python -m balance_monitor.params.parameter_docs docs/parameters.md

clean:
	rm -rf $(VENV) $(OUT) build install log
