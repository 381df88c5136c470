# SLURM through hydra-submitit-launcher: one array task per sweep job.
#   python scripts/train.py -m +exp=ablate_qu hydra/launcher=slurm hydra.launcher.partition=<p>
# A paper_improved run takes about 15 min on one core (docs/results/README.md); one CPU per task
# matches `threads: 1`. Job logs: <sweep dir>/.submitit/<job id>/.
defaults:
  - submitit_slurm
timeout_min: 120
cpus_per_task: 1
tasks_per_node: 1
mem_gb: 4
nodes: 1
array_parallelism: 64
