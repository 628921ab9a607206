# @package _global_
# doorkey16_grid's MDP (MiniGrid-DoorKey-16x16 layout 0, 100-step episodes, open the door) seen
# through MiniGrid's 7x7 agent view with its direction: not Markov, 76 % of the states share
# their view (docs/observations.md), so every table keyed by observation merges states; the
# deep path keys none. docs/RESULTS.md measures both here.
# A uniform random walk does not see the observation: it walks as in doorkey16_grid (10/10 seeds
# within the 100,000-step budget, median first success 24,667 steps; seeds 0-4 rerun here
# succeed at the very same steps).
# lash discover experiment=doorkey16_egocentric explorer=latent skills.learner=timed
# lash solve experiment=doorkey16_egocentric dag=<that run>/dag; lash baseline experiment=doorkey16_egocentric baseline=dqn
defaults:
  - doorkey16_grid
env:
  obs: egocentric
