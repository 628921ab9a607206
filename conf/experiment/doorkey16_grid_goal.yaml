# @package _global_
# doorkey16_grid's world with another task: reach the goal behind the door (key, door, goal in
# one 100-step episode). A reward-free DAG serves every task of its world, so solve takes the
# doorkey16_grid DAG: lash solve experiment=doorkey16_grid_goal dag=<a doorkey16_grid DAG>.
# The MDP is doorkey16_goal's, whose random walk reaches the goal with probability 0.36 % within
# the 100,000-step budget (benchmarks/random_walk.py on doorkey16_goal; the walk ignores the
# observation).
defaults:
  - doorkey16_grid
  - _self_
env:
  task: reach_goal
