# `lash baseline`: the comparison methods on the same task, budget, evaluation and metrics.
defaults:
  - env: fourrooms
  - agent: dqn
  - quality: default
  - train: default
  - baseline: dqn          # dqn | rnd | dceo | random | frontier | frontier_planned | latent
  - hydra: lash
  - _self_
  - experiment: null       # a benchmark preset: doorkey8, doorkey16_short, doorkey16_goal

command: baseline
seed: 0                    # agent seed: network init, ε-greedy, replay sampling
budget: 100000             # primitive env steps of the task phase
equal_total: null          # a DAG (as solve's dag=): budget += its discovery env steps, so the
                           # baseline gets as many env steps as LaSH spent discovering and solving;
                           # or those discovery steps as a number (a LaSH run's pretrain_env_steps)
torch_threads: 1
device: cpu                # cpu | auto (CUDA when torch sees one, else cpu) | cuda | cuda:N: where networks and updates run
progress: true
resume: false              # true: continue this run folder (hydra.run.dir=<folder>) from its last checkpoint

hydra:
  sweep:
    subdir: ${hydra.job.num}_${baseline.name}_seed${seed}
  help:
    header: |
      lash baseline: DQN, RND, DCEO or a random walk on a task, with the same budget, evaluation
      and metrics as `lash solve`.
    footer: |
      Examples:
        lash baseline baseline=dqn env=doorkey
        lash baseline baseline=dceo experiment=doorkey16_short
        lash baseline baseline=dqn experiment=doorkey16_short equal_total=outputs/discover/<run>/dag
        lash baseline -m baseline=dqn,rnd,dceo,random seed=0,1,2 hydra/launcher=joblib
