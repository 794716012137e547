# Two commands on a fresh machine:  make train  (a default training run)  and  make test.
# Each creates .venv on first use and installs what the project needs.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-$(shell cksum pyproject.toml | cut -d' ' -f1)
export MUJOCO_GL ?= egl

.PHONY: setup train test test-all lint format bench clean-venv

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	# the CPU build of torch first, so nothing below pulls a multi-GB CUDA build
	$(PY) -m pip install -q "torch==2.13.0"
	$(PY) -m pip install -q -e ".[dev]"
	rm -f $(VENV)/.installed-* && touch $(STAMP)

setup: $(STAMP)

# the default run: SAC on drone2d (conf/algo/sac.yaml); ARGS add to it (a later algo= or key= wins)
TRAIN_ARGS ?= algo=sac
train: $(STAMP)
	$(PY) launch/train.py $(TRAIN_ARGS) $(ARGS)

# the fast tier, after every change: every test not marked slow, in TEST_WORKERS processes (pytest-xdist;
# modules with a slow shared fixture stay on one worker)
TEST_WORKERS ?= 2
test: $(STAMP)
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadgroup -m "not slow" $(ARGS)

# everything, the slow tier included (learning runs, kill lives, Ray, sweeps, other CPUs): what CI runs
test-all: $(STAMP)
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadgroup $(ARGS)

# ruff (lint + format check) over the whole repository, mypy over the typed core (pyproject.toml says which files)
lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy

format: $(STAMP)
	$(VENV)/bin/ruff check --fix .
	$(VENV)/bin/ruff format .

bench: $(STAMP)
	$(PY) -m benchmarks all $(ARGS)

clean-venv:
	rm -rf $(VENV)
