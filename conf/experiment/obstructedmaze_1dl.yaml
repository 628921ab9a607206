# @package _global_
# MiniGrid ObstructedMaze-1Dl layout 0, full symbolic grid: pick up the key, unlock the door
# and pick up the blue ball behind it (MiniGrid's own reward).
# A uniform random walk succeeds in 10/10 seeds within the 100,000-step budget (median first success 13,986 steps); benchmarks/random_walk.py.
# Use the same preset for discover, solve and baseline: lash <command> experiment=obstructedmaze_1dl
defaults:
  - override /env: minigrid
env:
  id: MiniGrid-ObstructedMaze-1Dl-v0
  layout_seed: 0
  max_steps: null   # MiniGrid's own: 288
  task: reward
  obs: grid
budget: 100000      # task-phase env steps (solve, baseline); discover ignores it
