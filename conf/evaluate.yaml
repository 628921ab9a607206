# `lash evaluate`: run folders of discover, solve and baseline → success table and figures.
defaults:
  - _self_

command: evaluate
runs: outputs/multirun     # a folder, a glob, or a list [a, b]: every run folder below is read
group_by: []               # extra config keys to split rows by, e.g. [levels, explorer]
sort: env                  # env (LaSH first, then baselines) or a column, e.g. success_rate
layouts: separate          # separate: a table per layout_seed | pooled: one row over every layout (figures stay per layout)
only_env: null             # keep runs of this env name (fourrooms, doorkey) or env label
paired: null               # first, or a row's name: every row against it, run by run over the (layout, seed) pairs both ran (paired.md)
suite: null                # first, or a row's name: every task of a world together, a DAG's discovery counted once per seed, each row against it (suite.md)
figures: true
discover_figures: 1        # discover runs per env whose eigenvectors, skills and walks are drawn
walk_steps: 20000          # primitive steps of each random walk in the visitation figure
resamples: 10000           # bootstrap resamples for the 95 % intervals
seed: 0                    # bootstrap and random-walk seed

hydra:
  run:
    dir: outputs/evaluate/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
  help:
    app_name: lash evaluate
    header: |
      lash evaluate: read run folders (discover, solve, baseline) and write the success table
      (results.md, results.csv, results.json) and figures to the evaluate run folder.
    footer: |
      Examples:
        lash evaluate runs=outputs/multirun
        lash evaluate 'runs=[outputs/multirun/solve,outputs/multirun/baseline]' sort=success_rate
        lash evaluate runs=outputs/discover/fourrooms/<time>      # one discover run's figures
        lash evaluate runs=outputs/bench group_by=[levels]
        lash evaluate runs=outputs/bench layouts=pooled       # rows over layout_seed 0..4 together
        lash evaluate runs=outputs/bench layouts=pooled paired=first   # each row against the first, seed by seed
        lash evaluate runs=outputs/bench suite=first   # all tasks of a world together, discovery paid once
