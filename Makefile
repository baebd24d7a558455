# scalf_energy_ros: set-up, demo and tests from nothing.
#   make demo   set up (if needed) and run the simulated SCalf demo
#   make test   set up (if needed) and run the whole test suite
#   make check  the fast lane: no DDS, no Dask, no twin walks (under a minute)
# Set-up is idempotent and incremental: every step is a stamp file that depends on its inputs.

PYTHON   ?= python3.11
VENV     := $(CURDIR)/.venv
PY       := $(VENV)/bin/python
BUILD    := $(CURDIR)/build
STAMPS   := $(VENV)/.stamps
PYTEST_ARGS ?=

export AMENT_PREFIX_PATH := $(VENV)
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST
# Python caches its bytecode here even where the environment says not to: the suite starts
# hundreds of processes (CLI runs, nodes, Dask workers, pytest's workers), each of which would
# otherwise compile every module it imports again (make check: 117 -> 93 s of CPU)
unexport PYTHONDONTWRITEBYTECODE

PKG_SOURCES := setup.py setup.cfg package.xml resource/scalf_energy_ros \
               $(shell find scalf_energy_ros config launch -type f \( -name '*.py' -o -name '*.yaml' -o -name '*.xml' -o -name '*.json' -o -name '*.html' -o -name '*.js' -o -name '*.css' \) 2>/dev/null) \
               $(wildcard msg_defs/msg/*.msg)
MSG_SOURCES := msg_defs/CMakeLists.txt msg_defs/package.xml $(wildcard msg_defs/msg/*.msg)

.PHONY: setup demo test check coverage bench docs clean distclean

setup: $(STAMPS)/package

$(STAMPS)/venv: requirements.lock tools/fix_wheel_cmake_paths.py
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r requirements.lock
	$(PY) tools/fix_wheel_cmake_paths.py $(VENV)
	@mkdir -p $(STAMPS) && touch $@

$(STAMPS)/msgs: $(STAMPS)/venv $(MSG_SOURCES)
	@mkdir -p $(BUILD)
	$(VENV)/bin/cmake -S msg_defs -B $(BUILD)/scalf_energy_msgs \
	    -DCMAKE_PREFIX_PATH=$(VENV) -DCMAKE_INSTALL_PREFIX=$(VENV) \
	    -DPython3_EXECUTABLE=$(PY) -DBUILD_TESTING=OFF -DCMAKE_BUILD_TYPE=Release > $(BUILD)/cmake-configure.log 2>&1 \
	    || { cat $(BUILD)/cmake-configure.log; exit 1; }
	$(VENV)/bin/cmake --build $(BUILD)/scalf_energy_msgs -j 2 > $(BUILD)/cmake-build.log 2>&1 \
	    || { tail -50 $(BUILD)/cmake-build.log; exit 1; }
	$(VENV)/bin/cmake --install $(BUILD)/scalf_energy_msgs > $(BUILD)/cmake-install.log 2>&1 \
	    || { tail -50 $(BUILD)/cmake-install.log; exit 1; }
	@echo "scalf_energy_msgs built and installed into $(VENV)"
	@touch $@

$(STAMPS)/package: $(STAMPS)/msgs $(PKG_SOURCES)
	$(PY) -m pip install --quiet --disable-pip-version-check --no-build-isolation --no-deps --force-reinstall . > /dev/null
	@rm -rf build/lib build/bdist* *.egg-info
	@$(PY) tools/link_ros_executables.py scalf_energy_ros
	@echo "scalf_energy_ros installed into $(VENV)"
	@touch $@

# the live dashboard beside it: DASHBOARD_PORT=0 takes any free port (the demo prints the URL)
DASHBOARD_PORT ?= 0
demo: setup
	$(VENV)/bin/scalf-energy demo --out out/demo --overwrite --dashboard $(DASHBOARD_PORT)

# the suite runs on TEST_WORKERS pytest-xdist workers (a DDS domain block each, a test file's
# tests on one worker, so a module's twin or bag is built once, the longest files first)
TEST_WORKERS ?= 3
test: setup
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile $(PYTEST_ARGS)

# the same suite under branch coverage of scalf_energy_ros in the test processes (nodes and CLI
# runs in child processes are not traced; tracing makes it slower, so 'make test' does without):
# information, not a gate; the report is build/coverage.txt
coverage: setup
	@mkdir -p $(BUILD)
	COVERAGE_FILE=$(BUILD)/.coverage $(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile \
	    --cov=scalf_energy_ros --cov-branch --cov-report= $(PYTEST_ARGS)
	COVERAGE_FILE=$(BUILD)/.coverage $(PY) -m coverage report --sort=cover \
	    > $(BUILD)/coverage.txt 2>&1; tail -1 $(BUILD)/coverage.txt

# the fast lane: the model, the sensor path, bags, the CLI's quick paths, no DDS (a test that
# asks for a domain fails here), no Dask, no twin walks, nothing over two seconds
check: setup
	SCALF_FAST_LANE=1 $(PY) -m pytest -n 2 -m "not ros and not slow" -p no:cacheprovider \
	    $(PYTEST_ARGS)

docs: setup                   # the docs' figures and examples, regenerated from the package
	$(PY) tools/make_docs.py

bench: setup
	$(PY) benchmarks/model.py

clean:
	rm -rf $(BUILD) *.egg-info

distclean: clean
	rm -rf $(VENV)
