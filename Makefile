# Quick start: `make run` (set-up, then the main job) and `make test` (set-up, then every test).
SHELL := /bin/bash
.SHELLFLAGS := -eu -o pipefail -c
VENV := .venv
PY := $(VENV)/bin/python
BUILD := build/dev
JOBS ?= $(shell nproc)
STAMPS := .stamps
CMAKE_ARGS := -DCMAKE_BUILD_TYPE=Release -DDLOMIMIC_BUILD_TESTS=ON -DDLOMIMIC_BUILD_BENCHMARKS=ON \
              -DDLOMIMIC_MODULE_DIR=$(CURDIR)/python/dlomimic -DPython_EXECUTABLE=$(CURDIR)/$(PY)

.PHONY: setup build run test test-cpp test-python bench notebook clean

setup: $(STAMPS)/install build

$(STAMPS)/apt: debian-packages.txt tools/install-debian-packages.sh
	@mkdir -p $(STAMPS)
	tools/install-debian-packages.sh debian-packages.txt
	@touch $@

$(PY): $(STAMPS)/apt
	/usr/bin/python3 -m venv --system-site-packages $(VENV)
	@touch $@

# Editable install (the console script `dlomimic` and a path to python/); the module is built by CMake
# in $(BUILD), the same tree the C++ tests use, so nothing compiles twice. --no-deps: the runtime
# dependencies come from Debian (debian-packages.txt), some under other pip names (Debian's h5py is
# "h5py._debian_h5py_serial"), so pip cannot see them; the import check below verifies them instead.
$(STAMPS)/install: $(PY) pyproject.toml setup.py VERSION
	DLOMIMIC_BUILD_DIR=$(CURDIR)/$(BUILD) DLOMIMIC_CMAKE_ARGS="$(CMAKE_ARGS)" \
	  $(PY) -m pip install --no-build-isolation --no-index --no-deps -q -e .
	$(PY) -c "import numpy, h5py, matplotlib, tqdm, cv2, scipy, pytest, hypothesis, nbclient, distributed, zmq, optuna"
	@touch $@

# flock: several shells may build at once; one build tree, one builder at a time.
build: $(STAMPS)/install
	@mkdir -p $(BUILD)
	flock $(BUILD)/.lock sh -c 'cmake -S . -B $(BUILD) $(CMAKE_ARGS) > /dev/null && cmake --build $(BUILD) -j $(JOBS)'


run: setup
	$(VENV)/bin/dlomimic run --out out --overwrite

test-cpp: setup
	ctest --test-dir $(BUILD) --output-on-failure -j $(JOBS)

test-python: setup
	$(PY) -m pytest

test: test-cpp test-python

bench: setup
	$(VENV)/bin/dlomimic bench core

# Jupyter (Debian's jupyter-notebook) on the project's venv: registers the kernel "dlomimic"
# (.venv/bin/python, the committed notebooks' kernelspec) inside .venv and starts the server in
# notebooks/. Without a display: make notebook NOTEBOOK_ARGS="--no-browser --port 8888".
# As root (a container, the CI) Jupyter needs --allow-root.
NOTEBOOK_ARGS ?=
notebook: setup
	PYDEVD_DISABLE_FILE_VALIDATION=1 $(PY) -m ipykernel install --sys-prefix --name dlomimic \
	  --display-name "dlomimic (.venv)" > /dev/null
	JUPYTER_PATH=$(CURDIR)/$(VENV)/share/jupyter jupyter-notebook --notebook-dir=$(CURDIR)/notebooks \
	  $(if $(filter 0,$(shell id -u)),--allow-root) $(NOTEBOOK_ARGS)

clean:
	rm -rf build $(STAMPS) python/dlomimic/_core*.so
