"""Skills planned on the empirical model (``skills.learner=planned``).

The environments are deterministic and a level's nodes are frozen, so one observed execution of
node ``n`` from state ``s`` is its outcome ``(s', k)``. :class:`EmpiricalModel` keeps exactly the
executions that were seen (no state, action or transition that was not visited: by default
everything the run saw, ``skills.memory=level`` only the current level's phases), value
iteration solves every skill's eigen-purpose SMDP on that model, and the level's Q network is
then fitted to the planned values, so the DAG, its storage and its execution stay as they are.

This replaces DQN's sample-by-sample credit assignment, which rarely propagates the rare
transitions that matter (picking up the key, unlocking the door) into skills, by exact dynamic
programming over the same data. The plan itself is kept in the DAG (:class:`PlanTable`), so a
skill acts exactly as planned at every state the model holds; a fitted network is a poor copy of
a plan (it picked a planned-optimal node at only 41–66 % of DoorKey-16x16 states), so it only
covers the states the skill phase never saw."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from lash_cli.agents.dqn import QNetwork
from lash_cli.errors import check_finite
from lash_cli.skills.dag import PlanTable

UNKNOWN_MARGIN = 1.0
"""A node never executed from ``s`` is fitted to ``min_a Q(s, a) − UNKNOWN_MARGIN``: never
preferred there. Eigen-purpose rewards are scaled so one good primitive step is worth ~1."""


class EmpiricalModel:
    """Observed SMDP transitions ``(s, node) → (s', k)``, states indexed in order of first sight."""

    def __init__(self, obs_dim: int) -> None:
        self.obs_dim = obs_dim
        self.index: dict[bytes, int] = {}
        self.states: list[np.ndarray] = []
        self.outcomes: dict[tuple[int, int], tuple[int, int]] = {}

    def _id(self, obs: np.ndarray) -> int:
        key = obs.tobytes()
        i = self.index.get(key)
        if i is None:
            i = self.index[key] = len(self.states)
            self.states.append(np.array(obs, np.float32))
        return i

    def add(self, obs: np.ndarray, node: int, next_obs: np.ndarray, steps: int) -> None:
        state = self._id(obs)
        self.outcomes[(state, node)] = (self._id(next_obs), steps)

    def record(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, steps: int, _r: float, _t: bool
    ) -> None:
        """A :class:`~lash_cli.skills.execute.Walker` decision hook."""
        self.add(obs, node, next_obs, steps)

    @property
    def n_states(self) -> int:
        return len(self.states)

    def observations(self) -> np.ndarray:
        """``(S, obs_dim)``: the states in index order."""
        return np.stack(self.states) if self.states else np.zeros((0, self.obs_dim), np.float32)

    def arrays(self, prefix: str) -> dict[str, np.ndarray]:
        """States and outcome rows ``(s, node, s', k)``, for a checkpoint."""
        rows = [(s, n, s2, k) for (s, n), (s2, k) in self.outcomes.items()]
        return {
            f"{prefix}.states": self.observations(),
            f"{prefix}.outcomes": np.asarray(rows, np.int64).reshape(-1, 4),
        }

    @classmethod
    def from_arrays(cls, prefix: str, arrays: dict[str, np.ndarray]) -> EmpiricalModel:
        states = arrays[f"{prefix}.states"]
        model = cls(int(states.shape[1]))
        for obs in states:
            model._id(obs)
        for s, n, s2, k in arrays[f"{prefix}.outcomes"].tolist():
            model.outcomes[(s, n)] = (s2, k)
        return model

    def tables(self, n_nodes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(obs (S, dim), next (S, N) with −1 where unseen, steps (S, N))``."""
        nxt = np.full((self.n_states, n_nodes), -1, np.int64)
        steps = np.ones((self.n_states, n_nodes), np.int64)
        for (s, n), (s2, k) in self.outcomes.items():
            nxt[s, n], steps[s, n] = s2, k
        return self.observations(), nxt, steps


@dataclass
class Plan:
    """Planned Q values ``(heads, S, N)``, ``-inf`` where the model has no outcome."""

    q: np.ndarray
    known: np.ndarray  # (S, N) bool
    iterations: int

    def greedy(self, head: int, state: int) -> int | None:
        """The planned choice of skill ``head`` at a model state, None if nothing is known."""
        row = self.q[head, state]
        return int(row.argmax()) if np.isfinite(row).any() else None


def plan(
    f: np.ndarray, nxt: np.ndarray, steps: np.ndarray, gamma: float, tol: float = 1e-6
) -> Plan:
    """Value iteration on the empirical SMDP for every skill at once.

    ``f``: ``(S, heads)`` eigen-purposes at the model's states (sign and scale applied); a
    decision from ``s`` to ``s'`` earns ``f(s') − f(s)`` and bootstraps with ``gamma**k``. A state
    with no known outcome is worth 0, like a time limit."""
    known: np.ndarray = nxt >= 0
    has_data = np.asarray(known.any(axis=1))
    safe = np.where(known, nxt, 0)
    reward = np.where(known[None], f.T[:, safe] - f.T[:, :, None], 0.0)  # (H, S, N)
    discount = np.where(known, np.power(gamma, steps), 0.0)[None]
    value = np.zeros(f.shape[::-1])  # (H, S)
    horizon = int(np.ceil(np.log(tol) / np.log(gamma))) if gamma < 1 else 10 * len(f) + 1
    iterations = 0
    while iterations < max(1, horizon):
        iterations += 1
        q = np.where(known[None], reward + discount * value[:, safe], -np.inf)
        new = np.where(has_data[None], q.max(-1), 0.0)
        delta = float(np.abs(new - value).max()) if new.size else 0.0
        value = new
        if delta < tol:
            break
    return Plan(q=q, known=known, iterations=iterations)


def finite_targets(target: Plan, plan_heads: list[int]) -> np.ndarray:
    """``(H, S, N)`` planned Q with each unseen node set below the state's known ones."""
    q = target.q[plan_heads]
    lowest = np.where(target.known[None], q, np.inf).min(-1, keepdims=True)
    lowest = np.where(np.isfinite(lowest), lowest, 0.0)
    return np.where(target.known[None], q, lowest - UNKNOWN_MARGIN).astype(np.float32)


def plan_table(obs: np.ndarray, target: Plan, plan_heads: list[int]) -> PlanTable:
    """The plan at every model state with a known outcome, for the DAG to execute exactly."""
    rows = np.flatnonzero(np.asarray(target.known.any(axis=1)))
    q = finite_targets(target, plan_heads)[:, rows].transpose(1, 0, 2)
    return PlanTable(obs=np.ascontiguousarray(obs[rows]), q=np.ascontiguousarray(q))


def fit_network(
    net: QNetwork,
    heads: list[int],
    obs: np.ndarray,
    target: Plan,
    plan_heads: list[int],
    steps: int,
    lr: float,
    seed: int,
    batch_size: int = 512,
) -> dict[str, float]:
    """Regress ``net``'s ``heads`` onto the planned Q of ``plan_heads`` at the model's states;
    nodes unseen from a state are fitted below its known ones. Returns the fit's loss and the
    share of (skill, state) pairs whose network argmax is a planned-optimal node."""
    q = target.q[plan_heads]  # (H, S, N)
    y = finite_targets(target, plan_heads)
    y_t = torch.as_tensor(y.transpose(1, 0, 2))  # (S, H, N)
    x_t = torch.as_tensor(obs)
    weights = torch.as_tensor(target.known.any(axis=1), dtype=torch.float32)  # states with data
    optim = torch.optim.Adam(net.parameters(), lr=lr)
    gen = torch.Generator().manual_seed(seed)
    n = len(obs)
    loss_value = float("nan")
    net.train()
    for _ in range(steps):
        idx = torch.randint(n, (min(batch_size, n),), generator=gen)
        pred = net(x_t[idx])[:, heads]
        per_state = nn.functional.mse_loss(pred, y_t[idx], reduction="none").mean((1, 2))
        loss = (per_state * weights[idx]).sum() / weights[idx].sum().clamp(min=1.0)
        loss_value = check_finite("losses/skill_fit", loss.item())
        optim.zero_grad(set_to_none=True)
        loss.backward()
        optim.step()
    net.eval()
    with torch.no_grad():
        choice = net(x_t)[:, heads].argmax(-1).numpy().T  # (H, S)
    best = q.max(-1, keepdims=True)
    picked = np.take_along_axis(q, choice[..., None], -1)[..., 0]
    with_data = np.asarray(target.known.any(axis=1))
    has = np.repeat(with_data[None], len(heads), 0)
    agree = float((np.isclose(picked, best[..., 0]) & has).sum() / max(1, has.sum()))
    return {"losses/skill_fit": loss_value, "skills/fit_agreement": agree}
