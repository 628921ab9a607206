# @package _global_
# doorkey16_short's MDP through the generic path: MiniGrid-DoorKey-16x16 layout 0, 100-step
# episodes, open the door, pickup and toggle only (as env=doorkey), seen as the full symbolic
# grid. Compare with doorkey16_short to see what the observation costs. (The generic state
# tells a closed door from a locked one, which env=doorkey merges: the same dynamics.)
# A uniform random walk succeeds in 10/10 seeds within the 100,000-step budget (median first success 24,667 steps); benchmarks/random_walk.py.
# Use the same preset for discover, solve and baseline: lash <command> experiment=doorkey16_grid
defaults:
  - override /env: minigrid
env:
  id: MiniGrid-DoorKey-16x16-v0
  layout_seed: 0
  max_steps: 100
  task: open_door
  obs: grid
  interactions: [pickup, toggle]
budget: 100000      # task-phase env steps (solve, baseline); discover ignores it
