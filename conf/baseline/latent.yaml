# DQN on the task whose ε-share of decisions is chosen by the frontier over cells of an untrained
# encoder's random smooth features (explorer=latent's rule before the DAG has a level), with no
# DAG: solve.explore=latent without skills or a Laplacian, the control for it.
defaults:
  - /explorer@latent: latent
  - _self_

name: latent
