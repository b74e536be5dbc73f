# From a fresh clone, with python3 >= 3.10 and make:
#   make figures   regenerate every figure at the paper's resolution (figures/)
#   make test      unit tests, then every notebook in its fast setting
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/installed.stamp
NOTEBOOKS := $(wildcard notebooks/*.ipynb)

# The meshes beside a clone (../shared/data) serve offline; see data/README.md.
ifndef DIRAC_DATA_DIR
ifneq ($(wildcard ../shared/data),)
export DIRAC_DATA_DIR := $(abspath ../shared/data)
endif
endif

# Sparse solves on 2 cores: threaded BLAS only oversubscribes them.
export OMP_NUM_THREADS ?= 1
export OPENBLAS_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

.PHONY: venv data test figures benchmark scaling clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 10))' || \
		{ echo "dirac needs Python >= 3.10; set PYTHON=/path/to/python3.x"; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -e '.[test,notebooks]'
	touch $@

data: venv
	$(BIN)/python -m dirac.data fetch

# Notebooks run in their fast setting and write their figures to a scratch
# directory, so that the committed full-resolution figures stay as they are.
# Both runs use every core (pytest-xdist), one BLAS thread per worker.
test: venv data
	$(BIN)/python -m pytest -n auto
	tmp=$$(mktemp -d) && trap 'rm -rf "$$tmp"' EXIT && \
		DIRAC_FAST=1 DIRAC_FIGURES_DIR="$$tmp" \
		$(BIN)/python -m pytest -n auto --nbmake --nbmake-kernel=python3 $(NOTEBOOKS)

figures: venv data
	$(BIN)/python -m dirac.repro

# Each route in its own process, in the default environment and with one
# thread (benchmarks/results/spectrum.json and .png); the scaling study up to
# icosphere(7) takes about an hour (scaling.json and .png).
benchmark: venv data
	$(BIN)/python -m benchmarks.spectrum

scaling: venv data
	$(BIN)/python -m benchmarks.scaling

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis
	find . -name __pycache__ -prune -exec rm -rf {} +
