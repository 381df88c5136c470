# hydra-submitit-launcher's local executor: each job in its own process through submitit, as on
# a cluster (the same pickling, job folders and logs as `slurm`) but on this machine. It starts
# every job at once (no cap): for real sweeps here use `local`, this one checks a cluster set-up.
#   python scripts/train.py -m +exp=smoke seed=0,1 hydra/launcher=submitit_local
# (This file shadows the plugin's own `submitit_local`, so it spells out all of its fields.)
_target_: hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher
submitit_folder: ${hydra.sweep.dir}/.submitit/%j   # job logs: <id>/*_log.out, *_log.err
timeout_min: 120
cpus_per_task: 1
gpus_per_node: null
tasks_per_node: 1
mem_gb: null
nodes: 1
name: ${hydra.job.name}
stderr_to_stdout: false
