# Every target does its own set-up on a fresh machine: Debian packages, .venv, the package.
PY      ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
APT_PKGS := libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri glslang-tools spirv-tools spirv-cross nodejs xvfb xauth chromium chromium-driver

.PHONY: setup demo test lint bench clean

$(BIN)/python:
	$(PY) -m venv $(VENV)

.setup-done: pyproject.toml package.json package-lock.json | $(BIN)/python
	@missing=""; for p in $(APT_PKGS); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	command -v npm >/dev/null 2>&1 || missing="$$missing npm"; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q --no-install-recommends $$missing; \
	fi
	npm ci --no-audit --no-fund --loglevel=error
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e ".[dev]"
	touch .setup-done

setup: .setup-done

demo: .setup-done
	$(BIN)/reliefkit demo

test: .setup-done
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -n 2 --dist loadgroup

lint: .setup-done
	$(BIN)/ruff check src tests benchmarks

bench: .setup-done
	$(BIN)/python benchmarks/bench_methods.py

clean:
	rm -rf $(VENV) node_modules .setup-done .pytest_cache .ruff_cache
