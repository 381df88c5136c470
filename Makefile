# Quick start: `make train` (paper experiment) and `make test` (test suite). Both set up .venv first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup train test test-slow lint format bench comparison

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

train: $(STAMP)
	$(BIN)/python scripts/train.py +exp=paper $(ARGS)

test: $(STAMP)
	$(BIN)/pytest -q $(ARGS)

test-slow: $(STAMP)
	$(BIN)/pytest -q -m slow $(ARGS)

lint: $(STAMP)
	$(BIN)/ruff check rlsmc scripts tests
	$(BIN)/ruff format --check rlsmc scripts tests

format: $(STAMP)
	$(BIN)/ruff format rlsmc scripts tests
	$(BIN)/ruff check --fix rlsmc scripts tests

bench: $(STAMP)
	$(BIN)/python scripts/bench_env.py

comparison: $(STAMP)
	PY=$(BIN)/python scripts/comparison.sh $(ARGS)
