# Two commands for a new user: `make run` (set up, then run the product on its embedded default) and `make test`.
SHELL := /bin/bash
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
EXAMPLE_PROMPT ?= a red t-shirt
OUT ?= out/example
PORT ?= 8000

.PHONY: run test install install-test node clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip

# Re-install only when the project's dependency files change.
$(VENV)/.installed: pyproject.toml sdk/pyproject.toml $(PY)
	$(PIP) install -q -e '.[test]'
	$(PIP) install -q -e sdk
	# pygarment's loader reads our pattern.json back in tests/pattern_export. Its wheel pins numpy<2 and pulls
	# nicegui, pyrender, cgal, libigl, CairoSVG and matplotlib, none of which the loader (pattern.core) imports, and
	# numpy<2 cannot sit beside torch 2.13 here; so the package alone (its loader needs numpy and svgpathtools).
	$(PIP) install -q --no-deps 'pygarment==2.0.2'
	touch $@

node_modules/.installed: package.json package-lock.json
	npm ci --no-audit --no-fund --loglevel=error
	touch $@

install: $(VENV)/.installed node_modules/.installed

install-test: install
	@bash tools/install_test_system_deps.sh chromium fonts-dejavu-core

run: install
	$(VENV)/bin/garmentdreamer serve --host 127.0.0.1 --port $(PORT)

test: install-test
	$(PY) -m pytest $(PYTEST_ARGS)

clean:
	rm -rf $(VENV) node_modules out .pytest_cache
