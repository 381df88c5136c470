# Quick start: `make train` (paper experiment) and `make test` (test suite). Both set up .venv first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup train test test-slow lint format bench results comparison plants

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

# The committed 5-seed results of the paper's experiment and of paper_improved (docs/results/).
SEEDS ?= 0,1,2,3,4
results: $(STAMP)
	$(BIN)/python scripts/train.py -m +exp=paper seed=$(SEEDS) trainer.progress=false \
		hydra.sweep.dir=docs/results/paper 'hydra.sweep.subdir=seed_$${seed}'
	$(BIN)/python scripts/train.py -m +exp=paper_improved seed=$(SEEDS) trainer.progress=false \
		hydra.sweep.dir=docs/results/paper_improved 'hydra.sweep.subdir=seed_$${seed}'

comparison: $(STAMP)
	PY=$(BIN)/python scripts/comparison.sh $(ARGS)

# The plant library (docs/plants.md): every plant experiment over PLANT_SEEDS and its
# nominal-only evaluation into docs/results/plants/<plant>/, then the table (README.md there).
PLANT_EXPS ?= inverted_pendulum duffing chain3 strict_feedback
PLANT_SEEDS ?= 0,1,2
plants: $(STAMP)
	for p in $(PLANT_EXPS); do \
		$(BIN)/python scripts/train.py -m +exp=$$p seed=$(PLANT_SEEDS) \
			hydra.sweep.dir=docs/results/plants/$$p 'hydra.sweep.subdir=seed_$${seed}' || exit 1; \
		$(BIN)/python scripts/evaluate.py +exp=$$p controller=nominal \
			hydra.run.dir=docs/results/plants/$$p/nominal || exit 1; \
	done
	$(BIN)/python scripts/plants_table.py docs/results/plants
