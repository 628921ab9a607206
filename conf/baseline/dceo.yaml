# Deep Covering Eigenoptions (Klissarov & Machado 2023): online Laplacian + one option per
# non-constant eigenvector (laplacian.d - 1 options), used for exploration; uses the task reward.
defaults:
  - /laplacian@laplacian: allo   # the discovery learner, trained online; changes below
  - _self_

name: dceo
option_prob: 0.9          # P(start an option | ε-exploration fires), else a random primitive
termination: 0.1          # per-step option termination probability (mean duration 10)
option_gamma: 0.99        # discount of the option learners
option_epsilon: 0.01      # ε of an executing option (DCEO's)
laplacian_every: 2        # learner updates per Laplacian gradient step
batching: 4               # k: each gradient step (critics, Laplacian) on k× the batch, k× less often: the same samples per env step in 1/k of the steps
trajectory_capacity: 200000
laplacian:
  d: 11                   # 10 options, as DCEO's MiniGrid runs
  hidden: [128, 128]      # narrower than discovery's 3×256: with batching, what brings DCEO to the others' speed
  batch_size: 128         # before batching (the Laplacian then sees 128 k pairs per step)
