# @package _global_
# MiniGrid KeyCorridorS3R3 layout 0, seen as the full symbolic grid: open the locked door with
# the key from another room, then pick up the ball behind it (MiniGrid's own reward).
# A uniform random walk succeeds in 10/10 seeds within the 100,000-step budget (median first success 11,776 steps); benchmarks/random_walk.py.
# Use the same preset for discover, solve and baseline: lash <command> experiment=keycorridor_s3r3
defaults:
  - override /env: minigrid
env:
  id: MiniGrid-KeyCorridorS3R3-v0
  layout_seed: 0
  max_steps: null   # MiniGrid's own: 270
  task: reward
  obs: grid
budget: 100000      # task-phase env steps (solve, baseline); discover ignores it
