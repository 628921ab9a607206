"""What running a DAG node produces, and the hook that sees every completed execution.

A :class:`~lash_cli.skills.execute.Walker` reports each node it finished, at every depth (a
skill's own decisions too), to one :data:`DecisionHook`; learners, explorers and the outcome
model all listen through it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass
class Outcome:
    """One node execution, as the task loop and the agents see it."""

    obs: np.ndarray  # observation after the node finished (or was cut)
    state: tuple[int, ...]  # tabular state after it
    steps: int  # primitive steps taken
    reward: float  # Σ γ^t r_t over those steps
    terminated: bool  # the task ended the episode
    ended: bool  # the episode ended (terminated or truncated)


DecisionHook = Callable[[np.ndarray, int, np.ndarray, int, float, bool], None]
"""``(obs, node, next_obs, primitive steps, discounted reward, terminated)`` of a completed
node execution."""


def chain(*hooks: DecisionHook | None) -> DecisionHook | None:
    """One hook that calls each given hook in order (None when none is given)."""
    live = [h for h in hooks if h is not None]
    if not live:
        return None
    if len(live) == 1:
        return live[0]

    def both(obs: np.ndarray, node: int, next_obs: np.ndarray, k: int, r: float, t: bool) -> None:
        for hook in live:
            hook(obs, node, next_obs, k, r, t)

    return both
