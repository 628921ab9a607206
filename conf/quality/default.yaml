# Ground truth: the exact state graph, its eigenvectors, per-state figures and random starts.
max_states: 20000    # enumerate the reachable states only up to this many; a bigger world runs without ground truth (its metrics say so)
