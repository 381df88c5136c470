# Quick start: `make train` (paper experiment) and `make test` (test suite). Both set up .venv first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup train test test-slow lint format bench bench-all results comparison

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

# Issue 6's benchmarks (needs the bench extra): docs/bench/results.json and the README table.
bench-all: $(STAMP)
	$(BIN)/pip install -q -e '.[dev,bench]'
	$(BIN)/python scripts/bench.py

# The committed 5-seed results of the paper's experiment and of paper_improved (docs/results/).
SEEDS ?= 0,1,2,3,4
results: $(STAMP)
	$(BIN)/python scripts/train.py -m +exp=paper seed=$(SEEDS) trainer.progress=false \
		hydra.sweep.dir=docs/results/paper 'hydra.sweep.subdir=seed_$${seed}'
	$(BIN)/python scripts/train.py -m +exp=paper_improved seed=$(SEEDS) trainer.progress=false \
		hydra.sweep.dir=docs/results/paper_improved 'hydra.sweep.subdir=seed_$${seed}'

comparison: $(STAMP)
	PY=$(BIN)/python scripts/comparison.sh $(ARGS)
