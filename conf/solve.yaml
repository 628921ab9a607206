# `lash solve`: learn an extrinsic task over primitives ∪ a frozen skill DAG (SMDP DQN, Sec. 5.1),
# or measure random walks over that action set (solve.mode=random_walk, Sec. 5.2).
defaults:
  - env: fourrooms
  - agent: dqn
  - quality: default
  - train: default
  - explorer@solve.latent: latent  # the cells of solve.explore=latent
  - hydra: lash
  - _self_
  - experiment: null       # a benchmark preset: doorkey8, doorkey16_short, doorkey16_goal

command: solve
seed: 0                    # agent seed: network init, ε-greedy, replay sampling
dag: latest                # latest | a DAG folder | a discover run folder | a glob matching one
runs_root: outputs         # where dag=latest looks for discover runs
budget: 100000             # primitive env steps of the task phase
torch_threads: 1
device: cpu                # cpu | auto (CUDA when torch sees one, else cpu) | cuda | cuda:N: where networks and updates run
progress: true
resume: false              # true: continue this run folder (hydra.run.dir=<folder>) from its last checkpoint

solve:
  actions: augmented       # augmented: primitives ∪ skills | options: skills only | primitives
  mode: dqn                # dqn: learn the task | random_walk: uniform over the action set
  levels: null             # use the skills of levels 1..levels only; null = all
  explore: epsilon         # the ε-share of decisions: epsilon: uniform over the action set (the paper) | frontier: baseline=frontier's explorer over the primitives, planning on this run's outcomes (exact observations as keys) | latent: the same frontier over cells of the DAG's Laplacian embedding (no state key: views, pixels; solve.latent.* as explorer=latent's)
  uniform_share: 0.0       # with solve.explore=frontier or latent: the share of its ε-decisions drawn uniformly over the whole action set instead, skills included (the rest the frontier's, over the primitives)

hydra:
  help:
    header: |
      lash solve: learn a task over primitives ∪ a frozen skill DAG (SMDP DQN), or walk randomly
      over that action set. The run folder gets metrics.json, figures and TensorBoard logs.
    footer: |
      Examples:
        lash solve env=doorkey dag=latest
        lash solve env=fourrooms dag=outputs/discover/fourrooms/<time>/dag solve.actions=options
        lash solve experiment=doorkey16_short dag=latest solve.mode=random_walk
        lash solve -m seed=0,1,2,3,4 dag=<folder> hydra/launcher=joblib
