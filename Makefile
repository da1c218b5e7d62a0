# glintguard — the two commands of README.md, plus benchmarks.
#   make demo   create .venv, install, run the main job (dense family, 10 seeds, 3 algorithms)
#   make test   create .venv, install, lint and run the whole test suite
#   make bench  speed targets (MPC step, scaling in N and K)
#   make campaign  the full Monte Carlo campaign (dense + sparse, 50 seeds, 3 algorithms)

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
PKGS   := src/glintguard_common src/ifds_planner src/shadow_predictor src/dfaa_altitude src/sim_bridge src/glintguard_sim

.PHONY: demo test bench campaign tune clean

$(STAMP): requirements-dev.txt $(wildcard src/*/setup.py)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements-dev.txt $(addprefix -e ,$(PKGS))
	touch $@

demo: $(STAMP)
	$(VENV)/bin/glintguard demo --out out/demo

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(PY) -m pytest

bench: $(STAMP)
	$(PY) -m pytest bench -p no:cacheprovider --benchmark-only --benchmark-columns=median,mean,stddev,rounds \
		-o testpaths=bench

campaign: $(STAMP)
	time $(VENV)/bin/glintguard campaign --scenario dense,sparse --runs 50 --seed 0 --workers 2 --out out/campaign

tune: $(STAMP)
	$(PY) bench/tune_baselines.py

clean:
	rm -rf $(VENV) out .pytest_cache .benchmarks
