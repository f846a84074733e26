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
# pygarment's loader reads our pattern.json back in tests/pattern_export. With its dependencies it would pull
# numpy 1.26 (it pins numpy<2; plyfile here needs numpy>=2) and ~40 packages (nicegui, pyrender, PyOpenGL, cgal,
# libigl, CairoSVG, matplotlib) that its loader (pattern.core) never imports; so the package alone: the loader
# needs only numpy and svgpathtools (the test extra).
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

# Two test processes (pytest-xdist), each taking whole files so a module's fixture (a file's sewn garments) is
# built once: most tests hold one core (the cloth engine and the numba kernels are single-threaded), so on 2 cores
# the suite takes ~14 min instead of ~24. TEST_WORKERS=0 runs it in one process.
TEST_WORKERS ?= 2

test: install-test
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile $(PYTEST_ARGS)

# The SIGKILL fault campaign (tests/service/test_fault_campaign.py, marked campaign): about 7 minutes on 2 cores,
# kept out of `make test` so the whole suite stays within CI's time.
test-faults: install-test
	$(PY) -m pytest -m campaign tests/service/test_fault_campaign.py

clean:
	rm -rf $(VENV) node_modules out .pytest_cache
