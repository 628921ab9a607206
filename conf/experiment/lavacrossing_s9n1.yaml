# @package _global_
# MiniGrid LavaCrossingS9N1 layout 0, full symbolic grid: cross the river of lava through its
# one gap and reach the goal; stepping into lava ends the episode, discovery's too.
# A uniform random walk succeeds in 10/10 seeds within the 100,000-step budget (median first success 446 steps); benchmarks/random_walk.py.
# Use the same preset for discover, solve and baseline: lash <command> experiment=lavacrossing_s9n1
defaults:
  - override /env: minigrid
env:
  id: MiniGrid-LavaCrossingS9N1-v0
  layout_seed: 0
  max_steps: null   # MiniGrid's own: 324
  task: reward
  obs: grid
budget: 100000      # task-phase env steps (solve, baseline); discover ignores it
