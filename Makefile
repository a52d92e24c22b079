# Every target does its own set-up on a fresh machine: Debian packages, .venv, the package.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
APT_PKGS := libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri glslang-tools spirv-tools spirv-cross xvfb xauth chromium chromium-driver valgrind

# the npm packages, pinned in package-lock.json: three.js and the PNG decoder (`reliefkit web`,
# the three.js export and its browser tests), naga-wasm (the WGSL export)
NODE_DONE := node_modules/.package-lock.json

.PHONY: setup demo test lint bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)

.setup-done: pyproject.toml | $(BIN)/python
	@missing=""; for p in $(APT_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q --no-install-recommends $$missing; \
	fi
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[dev]"
	touch .setup-done

# npm ci only when node_modules is missing or older than the lock: no network after the first run.
# Debian's nodejs and npm only where npm is missing, so a Node already on PATH is kept.
$(NODE_DONE): package.json package-lock.json
	@command -v npm >/dev/null 2>&1 || { \
	  echo "installing Debian packages: nodejs npm"; \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q --no-install-recommends nodejs npm; }
	npm ci --prefer-offline --no-audit --no-fund
	touch $(NODE_DONE)

setup: .setup-done $(NODE_DONE)

demo: .setup-done
	$(BIN)/reliefkit demo

# the kernels are compiled once, spread over the cores, before the tests' processes need them
test: .setup-done $(NODE_DONE)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m reliefkit._precompile
	$(BIN)/python -m pytest -n 2 --dist loadgroup

lint: .setup-done
	$(BIN)/ruff check src tests benchmarks

bench: .setup-done
	$(BIN)/python benchmarks/bench_methods.py

clean:
	rm -rf $(VENV) .setup-done .pytest_cache .ruff_cache node_modules
