# @package hydra.launcher
# SLURM multirun through hydra-submitit-launcher (`pip install hydra-submitit-launcher`):
#   lash discover -m seed=0,1,2,3,4,5,6,7,8,9 hydra/launcher=slurm hydra.launcher.partition=<yours>
# One CPU job per run; lash trains on CPU with one torch thread. Time and memory below come from
# runs measured on a 2-core machine (docs/cluster.md) with headroom; raise them for larger envs.
defaults:
  - submitit_slurm
  - _self_
timeout_min: 30          # per run, with headroom over the measured costs in docs/cluster.md
cpus_per_task: 1         # = torch_threads
mem_gb: 2                # peak RSS per run: docs/cluster.md
tasks_per_node: 1
nodes: 1
array_parallelism: 64    # runs of the sweep in the queue at once
max_num_timeout: 3       # requeue a preempted run; pass resume=true to continue it from its checkpoint
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
