# Quick start: `make train` (the recommended +exp=robust) and `make test` (test suite). Both set up
# .venv first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup train test test-slow lint format bench bench-all results results-robust results-peers comparison comparison-table comparison-suite plants

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

setup: $(STAMP)

train: $(STAMP)
	$(BIN)/python scripts/train.py +exp=robust $(ARGS)

test: $(STAMP)
	$(BIN)/pytest -q $(ARGS)

test-slow: $(STAMP)
	$(BIN)/pytest -q -m slow $(ARGS)

lint: $(STAMP)
	$(BIN)/ruff check rlsmc scripts tests benchmarks
	$(BIN)/ruff format --check rlsmc scripts tests benchmarks

format: $(STAMP)
	$(BIN)/ruff format rlsmc scripts tests benchmarks
	$(BIN)/ruff check --fix rlsmc scripts tests benchmarks

# The env step alone (benchmarks/envstep.py): docs/bench/env.json. Benchmarks run from the repo
# root as `python -m benchmarks[.<name>]`; they are not part of the installed package.
bench: $(STAMP)
	$(BIN)/python -m benchmarks.envstep $(ARGS)

# The required ablations (docs/sweeps.md), as population jobs (issue 15): each ablation is a Hydra
# sweep over its values of 3-agent populations (seed=0 trainer.population=3: seeds 0, 1, 2 in one
# process; hydra/launcher=local runs JOBS of them at a time), into docs/results/ablations/<name>/
# (agent_<k>/ dirs, each exactly a single run's), with the nominal SMC alone at each grid point in
# <name>/nominal/, then report.py's tables: docs/results/ablations/<name>.md. (q_u as ONE 12-agent
# job is +exp=ablate_qu_population: the same agents, one process, no parallel jobs.)
# Budget and parallelism: make ablations EPISODES=20 JOBS=2 (empty: the experiment's own values).
# `make ablation-tables` rewrites the tables (and those in docs/results/ablations/README.md)
# from the runs already there.
.PHONY: ablations ablation-tables
ABLATIONS ?= qu squash mismatch bound
EPISODES ?=
JOBS ?=
ABLATION_COLUMNS ?= rms_e1/train_start,rms_e1/generalisation,rms_track/train_start,max_abs_e1/train_start,tv_u/train_start,effort_u/train_start,episodes_to_threshold,wall_time_s
ablations: $(STAMP)
	@status=0; for name in $(ABLATIONS); do \
		dir=docs/results/ablations/$$name; \
		$(BIN)/python scripts/train.py -m +exp=ablate_$$name seed=0 trainer.population=3 \
			hydra/launcher=local trainer.progress=false \
			$(if $(EPISODES),trainer.episodes=$(EPISODES)) \
			$(if $(JOBS),hydra.launcher.n_jobs=$(JOBS)) hydra.sweep.dir=$$dir $(ARGS) || status=1; \
		$(BIN)/python scripts/evaluate.py -m +exp=ablate_$$name controller=nominal seed=0 \
			hydra.sweep.dir=$$dir/nominal || status=1; \
	done; $(MAKE) --no-print-directory ablation-tables || status=1; exit $$status

ablation-tables: $(STAMP)
	@status=0; for name in $(ABLATIONS); do \
		dir=docs/results/ablations/$$name; \
		$(BIN)/python scripts/report.py $$dir --columns $(ABLATION_COLUMNS) \
			--into docs/results/ablations/README.md:$$name > $$dir.md.tmp \
			&& mv $$dir.md.tmp $$dir.md || { rm -f $$dir.md.tmp; status=1; }; \
	done; exit $$status

# Issue 6's benchmarks (needs the bench extra): docs/bench/results.json and the README table.
bench-all: $(STAMP)
	$(BIN)/pip install -q -e '.[dev,bench]'
	$(BIN)/python -m benchmarks $(ARGS)

# The committed 5-seed results of the paper's experiment and of paper_improved (docs/results/).
SEEDS ?= 0,1,2,3,4
comma := ,
results: $(STAMP)
	$(BIN)/python scripts/train.py -m +exp=paper seed=$(SEEDS) trainer.progress=false \
		hydra.sweep.dir=docs/results/paper 'hydra.sweep.subdir=seed_$${seed}'
	$(BIN)/python scripts/train.py -m +exp=paper_improved seed=$(SEEDS) trainer.progress=false \
		hydra.sweep.dir=docs/results/paper_improved 'hydra.sweep.subdir=seed_$${seed}'
	$(MAKE) --no-print-directory results-robust

# The recommended recipe's 5 seeds, 30-34, that decided its adoption (E46, twenty-fourth session)
# (docs/results/robust/agent_<k>/) as one population job (≈ 60-75 min of one core for the five),
# reported on the test suite and the decision suite, with their report over seeds (report.md,
# --suite test);
# and the SB3 peers on a recipe's training distribution and sample budget (docs/results/peers/):
# 8 copies in one batched env, SB3's default update-to-data ratio (one gradient step per sample).
results-robust: $(STAMP)
	$(BIN)/python scripts/train.py +exp=robust seed=30 trainer.population=5 trainer.checkpoint_every=160 \
		'trainer.report_suites=[test,decision]' trainer.progress=false hydra.run.dir=docs/results/robust
	$(BIN)/python scripts/report.py docs/results/robust --suite test

# The SB3 peers on the footing of E34, the recipe until the fifteenth session (docs/baselines.md:
# its starts and plants, 112,000 samples; the committed peers', docs/results/peers/), observing
# what the recipe's policy observes (its critic's t left out: SB3's policy and critic share one
# observation). E42's footing (reference draws, 224,000 samples, the paper's quadratic reward;
# ≈ 1.2-3 h of one core per run): PEER_EXP=robust_e42, into docs/results/peers_robust_e42/; the
# current recipe's (the same with -|e1| - 0.1 |e2|): PEER_EXP=robust, into
# docs/results/peers_robust/. Each run checkpoints every 160 episodes' samples; the target picks
# up where it stopped: a run with metrics.json is done, one with peer_checkpoint.pt resumes
# exactly (its resuming invocation's own Hydra dir goes to /tmp). trainer.policy_average=0: SB3
# keeps the weights it trains (the average the recipe keeps is our method, not the footing;
# train_peer.py refuses it). At p = 1: 74-98 min of wall per run beside one other, 2-core EPYC.
PEER_EXP ?= robust_dhat
PEER_DIR ?= docs/results/$(if $(filter robust_dhat,$(PEER_EXP)),peers,peers_$(PEER_EXP))
PEER_ALGOS ?= td3 sac
results-peers: $(STAMP)
	@for algo in $(PEER_ALGOS); do for seed in $(subst $(comma), ,$(SEEDS)); do \
	  dir=$(PEER_DIR)/$$algo/seed_$$seed; \
	  if [ -f $$dir/metrics.json ]; then echo "$$dir: done"; continue; fi; \
	  where=hydra.run.dir=$$dir; \
	  if [ -f $$dir/peer_checkpoint.pt ]; then \
	    where="trainer.resume=$$dir hydra.run.dir=$${TMPDIR:-/tmp}/rlsmc-resume/$$algo-$$seed"; fi; \
	  echo "$$dir: $$where"; \
	  $(BIN)/python scripts/train_peer.py +exp=$(PEER_EXP) seed=$$seed peer=$$algo env.batch_size=8 \
	    'env.features=[e,x,x_hat,ref,d_hat]' +peer.kwargs.gradient_steps=8 trainer.policy_average=0 \
	    trainer.checkpoint_every=160 trainer.progress=false $$where || exit 1; \
	done; done

comparison: $(STAMP)
	PY=$(BIN)/python scripts/comparison.sh $(ARGS)

# The README's comparison table from the committed runs (docs/results/; docs/evaluation.md).
COMPARISON_RUNS := docs/results/model_based docs/results/paper docs/results/ddpg_mlp docs/results/td3_smc
COMPARISON_COLUMNS := rms_e1/train_start,rms_e1/generalisation,max_abs_e1/train_start,iae_e1/train_start,tv_u/train_start,effort_u/train_start,episodes_to_threshold,wall_time_s
comparison-table: $(STAMP)
	mkdir -p docs/results/comparison
	$(BIN)/python scripts/report.py $(COMPARISON_RUNS) --out docs/results/comparison \
		--columns $(COMPARISON_COLUMNS) --into README.md:comparison > /dev/null

# The README's test-suite table (docs/evaluation.md): one row per entry of COMPARISON_SUITE_LIST
# (the committed runs' dirs, the model-based laws'; an entry without run dirs is skipped with a
# note), each run's suite_test.json (evaluated first where missing: scripts/evaluate.py
# suite=test controller=policy|<law>), IQM [95 % CI] and median over seeds; full report in
# docs/results/suite_comparison/. `make comparison-suite ARGS=--no-evaluate`: read only.
COMPARISON_SUITE_LIST ?= conf/comparison/test_suite.yaml
comparison-suite: $(STAMP)
	$(BIN)/python scripts/suite_comparison.py --config $(COMPARISON_SUITE_LIST) \
		--out docs/results/suite_comparison --into README.md:suite-comparison $(ARGS) > /dev/null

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
	$(BIN)/python scripts/plants_table.py docs/results/plants --into README.md:plants
