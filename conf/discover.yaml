# `lash discover`: reward-free discovery of a Laplacian skill hierarchy (LaSH, Alg. 3).
defaults:
  - env: fourrooms
  - laplacian: allo
  - explorer: frontier
  - agent: dqn
  - quality: default
  - hydra: lash
  - _self_
  - experiment: null       # a benchmark preset: doorkey8, doorkey16_short, doorkey16_goal

command: discover
seed: 0                    # agent seed: exploration, network init, sampling
levels: 3                  # number of skill levels to discover
skills_per_level: 4        # skills per level: eigenvectors 2, 3, ... each with sign + and -
option_length: 5           # L: decisions a skill makes before it ends
explore_steps: 30000       # E: primitive env steps of exploration per level
max_node_steps: 1000       # cap on the primitive steps of one node execution
max_correlation: 0.9       # skip eigenvectors this correlated with one a DAG skill already uses
trajectory_capacity: 500000  # states kept for the Laplacian (data of all levels so far)
eval_starts: 32            # start states per skill for its stats in the manifest
torch_threads: 1           # torch threads; 2 are faster only while nothing else runs (docs/RESULTS.md)
device: cpu                # cpu | auto (CUDA when torch sees one, else cpu) | cuda | cuda:N: where networks and updates run
progress: true             # rich progress bars
resume: false              # true: continue this run folder (hydra.run.dir=<folder>) after its last completed level

skills:
  steps: 25000             # S: primitive env steps of skill learning per level
  network: multihead       # multihead: one network per level, a head per skill | separate: one DQN per skill
  explore_mix: 0.1         # share of decisions taken by the explorer while learning (Alg. 3's ε)
  epsilon_start: 1.0       # ε-greedy of the followed skill, linear from ...
  epsilon_end: 0.05        # ... to ...
  epsilon_fraction: 0.5    # ... over this share of skills.steps
  learner: planned         # planned: value iteration on the outcome model (what was seen), kept in the DAG | dqn: the off-policy learner on the eigen-purpose, as the paper | timed: dqn with a time-aware Q(s, node, decisions left), undiscounted over option_length
  replans: 5               # planned: times the plan is recomputed during skills.steps (behaviour follows it)
  fit_steps: 2000          # planned: gradient steps fitting the level's Q network to the plan
  memory: run              # run: planned plans on every outcome the run saw (frozen nodes' outcomes stay true), dqn and timed replay every decision the run made, exploration included | level: only this level's | phase: dqn, timed: only the skill phase's own decisions
  purpose: laplacian       # laplacian: the learned eigenvectors | random: an untrained encoder's outputs (same architecture, seed and scaling) | position: the Laplacian of the agent's x, y alone (env.obs=compact)
  hierarchy: dag           # dag: a level's skills act over primitives ∪ earlier skills | flat: over primitives only (no composition)
  reward_unit: decision    # dqn, timed: a level-l skill's reward in units of L^(l-1) good primitive steps (its longest decision), so the critic's Huber loss fits every level | step: one unit per good primitive step at every level (before)

# The off-policy learner's settings for skills (conf/agent/dqn.yaml), where skills differ from
# tasks. A skill acts for option_length decisions: a short horizon (γ=0.9) matches that and
# learned far better than γ=0.99 (docs/RESULTS.md); frequent target copies propagate values
# faster. The planned learner plans with this γ too (skills.learner=timed is undiscounted).
# DQN skills replay the run's experience, so one update per decision pays (docs/RESULTS.md).
agent:
  gamma: 0.9
  target_update: 100
  train_freq: 1
  replay: uniform          # the eigen-purpose rewards are dense; the measured defaults used uniform replay

hydra:
  help:
    header: |
      lash discover: reward-free discovery of a Laplacian skill hierarchy (LaSH, Alg. 3).
      Per level: explore with the current skills, learn the Laplacian representation,
      learn skills_per_level eigen-purpose skills (planned on the transitions seen, or
      skills.learner=dqn), save the DAG to <run>/dag/.
    footer: |
      Examples:
        lash discover env=fourrooms levels=3
        lash discover env=doorkey env.size=8 levels=3 seed=1
        lash discover -m seed=0,1,2 hydra/launcher=joblib
        lash discover --cfg job
