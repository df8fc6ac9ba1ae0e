# ossid-sim: `make demo` and `make test` work on a fresh Debian machine.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
APT_PACKAGES := libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1 libusb-1.0-0
export PYOPENGL_PLATFORM ?= egl

.PHONY: setup photoreal test test-all lint format demo bench clean

setup: $(STAMP)

# Debian packages for offscreen EGL rendering (Mesa llvmpipe) and open3d; installed only when missing.
apt-deps:
	@missing=""; for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing; \
	fi

$(STAMP): requirements.txt pyproject.toml
	@$(MAKE) --no-print-directory apt-deps
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-deps -e .
	@touch $(STAMP)

# the optional Blender render backend (~900 MB; Python 3.11): render.backend=blenderproc
photoreal: setup
	$(PY) -m pip install -q -r requirements-photoreal.txt

test: setup
	$(PY) -m pytest -m "not slow" -q

test-all: setup
	$(PY) -m pytest -q

lint: setup
	$(VENV)/bin/ruff check . && $(VENV)/bin/ruff format --check .

format: setup
	$(VENV)/bin/ruff format . && $(VENV)/bin/ruff check --fix .

demo: setup
	$(VENV)/bin/ossid demo

bench: setup
	$(PY) bench/sim_throughput.py

clean:
	rm -rf runs .pytest_cache .ruff_cache
