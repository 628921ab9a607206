# @package _global_
# MiniGrid UnlockPickup layout 0, full symbolic grid: find the key, unlock the door to the
# other room and pick up the box there (MiniGrid's own reward).
# A uniform random walk succeeds in 10/10 seeds within the 100,000-step budget (median first success 11,721 steps); benchmarks/random_walk.py.
# Use the same preset for discover, solve and baseline: lash <command> experiment=unlockpickup
defaults:
  - override /env: minigrid
env:
  id: MiniGrid-UnlockPickup-v0
  layout_seed: 0
  max_steps: null   # MiniGrid's own: 288
  task: reward
  obs: grid
budget: 100000      # task-phase env steps (solve, baseline); discover ignores it
