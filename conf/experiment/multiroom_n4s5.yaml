# @package _global_
# MiniGrid MultiRoom-N4-S5 layout 0, full symbolic grid: open the doors of four rooms in a row
# and reach the goal in the last (MiniGrid's own reward).
# A uniform random walk succeeds in 1/10 seeds within the 100,000-step budget (median first success 80,712 steps); benchmarks/random_walk.py.
# Use the same preset for discover, solve and baseline: lash <command> experiment=multiroom_n4s5
defaults:
  - override /env: minigrid
env:
  id: MiniGrid-MultiRoom-N4-S5-v1   # v0 is a legacy id that builds 6 rooms
  layout_seed: 0
  max_steps: null   # MiniGrid's own: 80
  task: reward
  obs: grid
budget: 100000      # task-phase env steps (solve, baseline); discover ignores it
