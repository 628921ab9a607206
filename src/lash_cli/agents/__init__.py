"""Learners that act: ``learner`` (the one off-policy learner, its critics, schedules and
relabel hooks), ``task`` (agents of solve and the dqn/rnd/random baselines), ``rnd`` and
``dceo``."""
