# glintguard — the two commands of README.md, plus benchmarks.
#   make demo   create .venv, install, run the main job (dense family, 10 seeds, 3 algorithms)
#   make test   create .venv and .venv-jazzy (Ubuntu 24.04's numpy 1.26 / scipy 1.11, constraints-jazzy.txt),
#               lint, and run every test side by side where it can (tools/test-all): the core tests in both
#               venvs and mypy, the rclpy tests against a real ROS 2 Jazzy (make test-ros, tools/ros-test),
#               the image built and a flight across containers (make test-containers)
#   make bench  speed targets (MPC step, scaling in N and K) and the suite's onboard footprint
#   make docs   the generated docs rewritten: docs/results.md and README's results from docs/data, docs/parameters.md
#               from the code (make results-data flies the simulated results in docs/data again: about 35 min on 2 cores)
#   make image  the container image glintguard:jazzy, built offline (docs/containers.md)
#   make campaign  the full Monte Carlo campaign (dense + sparse, 50 seeds, 3 algorithms)
#   make sitl-campaign  dense missions against the real ArduPilot / PX4 SITLs, compared with the simulation
#   make site-flights  the example geographic mission on both real SITLs from a bank take-off

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
JAZZY  := .venv-jazzy
TYPED  := .venv-typecheck
NODES  := $(wildcard src/*/*/node.py)
JSTAMP := $(JAZZY)/.installed
PKGS   := src/glintguard_common src/ifds_planner src/shadow_predictor src/dfaa_altitude src/sim_bridge src/glintguard_sim \
          src/glintguard_bringup

.PHONY: demo test test-jazzy test-ros test-ros-sitl test-containers image typecheck bench docs results-data campaign sitl-campaign \
	site-flights tune clean

# each venv in two steps: the libraries (requirements.txt, the union of the packages' dependencies), which
# `make test` installs into both venvs at once, then the packages themselves, editable, one venv after the
# other (both write the same egg-info folders in src/)
$(VENV)/.libraries: requirements.txt requirements-dev.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt -r requirements-dev.txt
	touch $@

$(STAMP): $(VENV)/.libraries $(wildcard src/*/setup.py)
	$(PY) -m pip install --quiet $(addprefix -e ,$(PKGS))
	touch $@

demo: $(STAMP)
	$(VENV)/bin/glintguard demo --out out/demo

# the venvs' libraries installed at once; then tools/test-all: ruff; the image built in the background; the
# real-time core tests beside the CPU-bound ones, the numpy 1.26 run and mypy; then the rclpy tests; then the
# container tests
test:
	$(MAKE) -j2 $(STAMP) $(JSTAMP)
	bash tools/test-all

$(TYPED)/.installed: requirements-typecheck.txt
	$(PYTHON) -m venv $(TYPED)
	$(TYPED)/bin/python -m pip install --quiet -r requirements-typecheck.txt
	mkdir -p $(TYPED)/rclpy-src && cp -r $(TYPED)/lib/python*/site-packages/rclpy $(TYPED)/rclpy-src/
	touch $@

# mypy over the rclpy glue; rclpy's sources are on MYPYPATH because the package has no py.typed marker
# (message packages are not installable here: their imports are not followed)
typecheck: $(TYPED)/.installed
	MYPYPATH=$(TYPED)/rclpy-src:$(subst $(eval) ,:,$(filter-out src/glintguard_sim,$(PKGS))) \
		$(TYPED)/bin/mypy --ignore-missing-imports \
		--follow-imports=silent $(NODES)

# --system-site-packages: a ROS 2 installed for the system Python (apt's python3-*, or install-ros's pip
# packages) is visible to this venv, whose numpy/scipy pins are Ubuntu 24.04's
$(JAZZY)/.libraries: requirements.txt requirements-dev.txt constraints-jazzy.txt
	$(PYTHON) -m venv --system-site-packages $(JAZZY)
	$(JAZZY)/bin/python -m pip install --quiet --upgrade pip
	$(JAZZY)/bin/python -m pip install --quiet -c constraints-jazzy.txt -r requirements.txt -r requirements-dev.txt
	touch $@

$(JSTAMP): $(JAZZY)/.libraries $(STAMP) $(wildcard src/*/setup.py)
	$(JAZZY)/bin/python -m pip install --quiet -c constraints-jazzy.txt $(addprefix -e ,$(PKGS))
	touch $@

# the core tests under the Jazzy library versions (the wall-clock flights, whole simulated campaigns and
# colcon run once, above; the rclpy flights of test-ros fly whole missions under these versions)
test-jazzy: $(JSTAMP)
	$(JAZZY)/bin/python -c "import numpy, scipy; print('numpy', numpy.__version__, 'scipy', scipy.__version__)"
	$(JAZZY)/bin/python -m pytest -m "not live and not ros and not campaign"

# ROS 2 Jazzy (sourced, /opt/ros/jazzy, or ../shared/ros2/install-ros), colcon build of ros2_ws, rclpy tests
test-ros: $(JSTAMP)
	bash tools/ros-test

# the dense mission through the ROS graph against the real ArduPilot SITL (opt-in: ~4 min of real time)
test-ros-sitl: $(JSTAMP)
	GLINTGUARD_ROS_SITL=$(or $(AUTOPILOT),ardupilot) ROS_TESTS=tests/ros/sitl_flight.py bash tools/ros-test -s

bench: $(STAMP) $(JSTAMP)
	$(PY) -m pytest bench -p no:cacheprovider --benchmark-only --benchmark-columns=median,mean,stddev,rounds \
		-o testpaths=bench
	GLINTGUARD_IMAGE=$$(docker image inspect glintguard:jazzy > /dev/null 2>&1 && echo glintguard:jazzy) \
		ROS_TESTS=bench/ros_footprint.py bash tools/ros-test -s -p no:warnings

# the docs generated from the code and committed data; a test fails when one is stale
docs: $(STAMP)
	$(PY) -m glintguard_bringup.parameters_doc docs/parameters.md
	$(PY) -m glintguard_sim.experiments.results_doc README.md docs/results.md

results-data: $(STAMP)
	time $(PY) -m glintguard_sim.experiments.results_doc --rerun

# the image glintguard:jazzy with nothing pulled from a registry (docs/containers.md)
image:
	bash tools/make-image

# the image built, then flown across containers (skipped, saying why, where no Docker daemon can run)
test-containers: $(JSTAMP)
	bash tools/container-test

campaign: $(STAMP)
	time $(VENV)/bin/glintguard campaign --scenario dense,sparse --runs 50 --seed 0 --workers 2 --out out/campaign \
		$(if $(SCHEDULER),--scheduler $(SCHEDULER))

# dense and physical missions against the real ArduPilot and PX4 SITLs of ../shared/sitl (real time, ~2.8 min a
# flight, one ArduPilot beside one PX4: about 2 h for 10 seeds; LANES=2 halves that on 4 or more cores, but on 2
# it starves PX4's SIH: docs/bridge.md), then the autopilots' tracking-error budget
LANES ?= 1
sitl-campaign: $(STAMP)
	time $(VENV)/bin/glintguard sitl-campaign --scenario dense,physical --runs 10 --seed 10 --ardupilot-lanes $(LANES) \
		--out out/sitl-campaign
	$(VENV)/bin/glintguard tracking-budget out/sitl-campaign/flights --out out/sitl-campaign/budget

# the example site (examples/site) on the real ArduPilot and PX4 SITLs from a bank take-off (~5 min):
# docs/data/site_flights and docs/missions.md's table
site-flights: $(STAMP)
	$(PY) bench/site_flights.py

tune: $(STAMP)
	$(PY) bench/tune_baselines.py $(if $(SCHEDULER),--scheduler $(SCHEDULER))

clean:
	rm -rf $(VENV) $(JAZZY) $(TYPED) out .pytest_cache .benchmarks ros2_ws/build ros2_ws/install ros2_ws/log
