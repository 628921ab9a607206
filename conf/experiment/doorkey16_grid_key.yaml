# @package _global_
# doorkey16_grid's world with another task: pick up the key (the first step of the door's and the
# goal's tasks). A reward-free DAG serves every task of its world, so solve takes the
# doorkey16_grid DAG: lash solve experiment=doorkey16_grid_key dag=<a doorkey16_grid DAG>.
# A uniform random walk succeeds in 10/10 seeds within the 100,000-step budget (median first success 432 steps); benchmarks/random_walk.py.
defaults:
  - doorkey16_grid
  - _self_
env:
  task: pickup:key
