#!/usr/bin/env bash
# The paper's comparison table over seeds with every baseline (docs/evaluation.md):
#
#   scripts/comparison.sh [OUT] [SEEDS] [override ...]   defaults: outputs/comparison 0,1,2,3,4
#
# Extra overrides go to every sweep (e.g. trainer.episodes=2 env.horizon=10 for a dry run); the
# run dirs are then named by job number only.
# Two training sweeps (DDPG with the SMC head and with the unstructured MLP actor; TD3 with the
# SMC head), one evaluation sweep of the model-based controllers and their figures (training
# runs draw their own), then scripts/report.py.
# A failed sweep job leaves failure.json and the rest go on; the report lists it by name.
set -u
OUT=${1:-outputs/comparison}
SEEDS=${2:-0,1,2,3,4}
EXTRA=("${@:3}")
if ((${#EXTRA[@]})); then  # long override lists would exceed the file-name limit in run dirs
  EXTRA+=('hydra.sweep.subdir=${hydra.job.num}')
fi
PY=${PY:-.venv/bin/python}
status=0
$PY scripts/train.py -m +exp=paper actor=smc_head,mlp "seed=$SEEDS" trainer.progress=false \
  "hydra.sweep.dir=$OUT/ddpg" "${EXTRA[@]}" || status=1
$PY scripts/train.py -m +exp=paper loss=td3 "seed=$SEEDS" trainer.progress=false \
  "hydra.sweep.dir=$OUT/td3" "${EXTRA[@]}" || status=1
$PY scripts/evaluate.py -m +exp=paper controller=nominal,oracle,boundary_layer,super_twisting \
  "hydra.sweep.dir=$OUT/model_based" "${EXTRA[@]}" || status=1
$PY scripts/figures.py "$OUT"/model_based/*/ > /dev/null || status=1
$PY scripts/report.py "$OUT" || status=1
exit $status
