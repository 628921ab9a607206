# @package _global_
# MiniGrid-DoorKey-8x8 with a new layout every episode (env.layout_seed=episode): key, door,
# wall and goal move between episodes. 100-step episodes, the full symbolic grid, MiniGrid's
# reward (reach the goal). The task's layouts are seeds 1000-1999; discover on other seeds
# (env.layout_range=[0,1000]) to ask whether skills transfer to layouts never seen.
# A uniform random walk succeeds in 9/10 seeds within the 100,000-step budget (median first success 27,993 steps); benchmarks/random_walk.py.
# lash discover experiment=doorkey8_layouts env.layout_range=[0,1000] explorer=latent skills.learner=timed
# lash solve experiment=doorkey8_layouts dag=<that run>/dag; lash baseline experiment=doorkey8_layouts baseline=dqn
defaults:
  - override /env: minigrid
env:
  id: MiniGrid-DoorKey-8x8-v0
  layout_seed: episode
  layout_range: [1000, 2000]
  max_steps: 100
  task: reward
  obs: grid
budget: 100000      # task-phase env steps (solve, baseline); discover ignores it
