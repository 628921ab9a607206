# @package _global_
# The paper's DoorKey-16x16 protocol, as closely as the paper describes it: DQN skills on the
# eigen-purposes, greedy skill chaining for exploration (Alg. 2), 3 levels × 4 = 12 options of
# length 5, on doorkey16_short's MDP (layout 0, open the door). Episode length: the paper does
# not state it; its primitives row (0 % of seeds) cannot happen at MiniGrid's default of 2,560
# steps, where a random walk opens this door in every seed (median ~2,400 steps), so 100-step
# episodes (as doorkey16_short) are the inference.
# discover preset; tasks: doorkey16_short
#   lash discover experiment=paper_doorkey seed=S
#   lash solve experiment=doorkey16_short seed=S dag=<that run>/dag      # and solve.levels=1
defaults:
  - override /env: doorkey
  - override /explorer: greedy
env:
  size: 16
  layout_seed: 0
  max_steps: 100
  task: open_door
levels: 3
skills_per_level: 4
option_length: 5
skills:
  learner: dqn
  memory: phase  # each level's skills learn from their own skill phase's decisions
  reward_unit: step  # one unit per good primitive step at every level, as the paper's reward
agent:
  train_freq: 4  # Nature DQN's
