# The one off-policy learner (DQN skills, solve, every baseline): double DQN with a hard-copied
# target network, replay, ε and β schedules.
hidden: [256, 256]     # MLP widths
lr: 0.0005             # Adam learning rate
gamma: 0.99            # discount per primitive step (SMDP: gamma^k per decision)
batch_size: 128
buffer_size: 100000    # replay capacity in decisions
learning_starts: 1000  # decisions stored before the first update
train_freq: 4          # decisions between gradient steps (Nature DQN, DCEO: 4)
target_update: 500     # gradient steps between target-network copies
double: true
max_grad_norm: 10.0
replay: prioritized    # prioritized (as the paper) | uniform
per_alpha: 0.6         # prioritized replay: P(i) ∝ (|δ|+ε)^α
per_beta: 0.4          # importance-weight exponent, annealed to 1 over the learner's run (a task's budget, a level's skills.steps)
log_every: 100         # gradient steps between loss scalars in TensorBoard
torso: auto            # auto: MLP for env.obs=compact, the cnn torso for grid, egocentric, pixels | mlp | cnn | embed: a learned vector per cell code into the cnn stack, grid and egocentric only (every network: Q, Laplacian encoder, RND, DCEO)
clip_targets: false    # clip the task critic's bootstrapped target to the range the task's return can take (a predicate task [0, 1], env.task=reward [-1, 1]; not with baseline=rnd); stops a decision that loops on its state from inflating Q (solve and baseline only; docs/RESULTS.md, "The task's final policy")
operator: bellman       # the task critic's target: bellman | consistent (a decision that leaves the observation as it was bootstraps on itself, Bellemare et al. 2016; needs observations that tell states apart, not egocentric) (solve and baseline only; docs/RESULTS.md, "The task's final policy")
