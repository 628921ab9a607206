# @package hydra.launcher
# Multirun on a running Ray cluster through hydra-ray-launcher (`pip install -e '.[ray]'`):
#   ray start --head                    # on this machine; or join an existing cluster's head
#   lash baseline -m seed=0,1,2,3 baseline=random,frontier hydra/launcher=ray_cluster
# Each run is one Ray task with one CPU (lash trains on CPU with one torch thread). Without a
# cluster, `hydra/launcher=ray` (the plugin's own config) starts a Ray instance in the process.
defaults:
  - ray
  - _self_
ray:
  init:
    address: auto        # the cluster `ray start` began; an address like ray://host:10001 for a remote one
    object_store_memory: null  # the plugin would set 75 MB, which ray refuses when joining a cluster
  remote:
    num_cpus: 1          # = torch_threads
