# The task phase of solve and every baseline: ε schedule and the final policy's evaluation.
epsilon_start: 1.0         # ε-greedy over the action set, linear from ...
epsilon_end: 0.05          # ... to ...
exploration_fraction: 0.5  # ... over this share of the budget (CleanRL's default)
eval_episodes: 20          # episodes of the final policy after training
eval_epsilon: 0.05         # ε of that evaluation (CleanRL's evaluate)
max_node_steps: 1000       # cap on the primitive steps of one node (skill) execution
