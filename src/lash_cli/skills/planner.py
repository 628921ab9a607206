"""Skills planned on the outcome model (``skills.learner=planned``, the default).

Value iteration solves every skill's eigen-purpose SMDP on the run's
:class:`~lash_cli.skills.model.OutcomeModel` (exactly the executions that were seen: by default
everything the run saw, with ``skills.memory=level`` only the current level's), and the level's
Q network is then fitted to the planned values, so the DAG, its storage and its execution stay
as they are.

This replaces DQN's sample-by-sample credit assignment, which rarely propagates the rare
transitions that matter (picking up the key, unlocking the door) into skills, by exact dynamic
programming over the same data. The plan itself is kept in the DAG (:class:`PlanTable`), so a
skill acts exactly as planned at every state the model holds; a fitted network is a poor copy
of a plan (docs/RESULTS.md), so it only covers the states the skill phase never saw."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from lash_cli.agents.learner import LogFn
from lash_cli.config.agent import DQNConfig
from lash_cli.core import device
from lash_cli.core.errors import check_finite
from lash_cli.core.networks import QNetwork
from lash_cli.skills.dag import PlanTable
from lash_cli.skills.execute import Walker
from lash_cli.skills.learner import LevelSkills, level_critics
from lash_cli.skills.model import OutcomeModel, value_iteration
from lash_cli.skills.purpose import EigenPurpose

UNKNOWN_MARGIN = 1.0
"""A node never executed from ``s`` is fitted to ``min_a Q(s, a) − UNKNOWN_MARGIN``: never
preferred there. Eigen-purpose rewards are scaled so one good primitive step is worth ~1."""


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
    safe = np.where(known, nxt, 0)
    reward = np.where(known[None], f.T[:, safe] - f.T[:, :, None], 0.0)  # (H, S, N)
    horizon = int(np.ceil(np.log(tol) / np.log(gamma))) if gamma < 1 else 10 * len(f) + 1
    q, iterations = value_iteration(
        nxt, steps, gamma, reward=reward, tol=tol, max_iterations=horizon
    )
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
    y_t = device.tensor(y.transpose(1, 0, 2))  # (S, H, N)
    x_t = device.tensor(obs)
    weights = device.tensor(target.known.any(axis=1), dtype=torch.float32)  # states with data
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
        choice = device.numpy(net(x_t)[:, heads].argmax(-1)).T  # (H, S)
    best = q.max(-1, keepdims=True)
    picked = np.take_along_axis(q, choice[..., None], -1)[..., 0]
    with_data = np.asarray(target.known.any(axis=1))
    has = np.repeat(with_data[None], len(heads), 0)
    agree = float((np.isclose(picked, best[..., 0]) & has).sum() / max(1, has.sum()))
    return {"losses/skill_fit": loss_value, "skills/fit_agreement": agree}


class PlannedSkills:
    """The level's skills planned on the outcome model: replanned ``replans`` times during the
    phase (the behaviour follows the latest plan), then fitted into the level's network(s)."""

    def __init__(
        self,
        walker: Walker,
        model: OutcomeModel,
        purpose: EigenPurpose,
        n_skills: int,
        n_actions: int,
        network: str,
        cfg: DQNConfig,
        steps: int,
        replans: int,
        fit_steps: int,
        level: int | None,
        seed: int,
        rng: np.random.Generator,
        log: LogFn | None = None,
    ) -> None:
        dag = walker.dag
        self.walker, self.model, self.purpose = walker, model, purpose
        self.n_actions, self.cfg, self.fit_steps, self.seed = n_actions, cfg, fit_steps, seed
        self.level, self.rng, self.log = level, rng, log
        self.critics = level_critics(dag.spec, n_actions, n_skills, network, cfg, seed)
        self.every = steps / replans
        self.next_plan = self.every
        self.current: Plan | None = None

    def _plan(self) -> Plan:
        nxt, steps = self.model.tables(self.n_actions, self.level)
        return plan(self.purpose.batch(self.model.observations()), nxt, steps, self.cfg.gamma)

    def greedy(self, skill: int, obs: np.ndarray, left: int) -> int:
        state = self.model.get(obs)
        choice = None
        if self.current is not None and state is not None and state < self.current.q.shape[1]:
            choice = self.current.greedy(skill, state)
        return int(self.rng.integers(self.n_actions)) if choice is None else choice

    def observe(
        self, obs: np.ndarray, node: int, next_obs: np.ndarray, k: int, r: float, t: bool
    ) -> None:
        pass  # the outcome model hears every decision through the walker already

    def after(self, done: int) -> None:
        if done >= self.next_plan:
            self.current = self._plan()
            self.next_plan += self.every

    def finish(self) -> LevelSkills:
        """Fit the network(s) to the final plan; log the fit and the model's size."""
        target = self._plan()
        obs = self.model.observations()
        n_skills = target.q.shape[0]
        jobs = (
            [(self.critics[0].q, list(range(n_skills)), list(range(n_skills)))]
            if len(self.critics) == 1
            else [(c.q, [0], [i]) for i, c in enumerate(self.critics)]
        )
        step = self.walker.env_steps
        for i, (net, heads, plan_heads) in enumerate(jobs):
            stats = fit_network(
                net, heads, obs, target, plan_heads, self.fit_steps, self.cfg.lr, self.seed + i
            )
            if self.log is not None:
                for tag, value in stats.items():
                    self.log(tag, value, step)
        if self.log is not None:
            self.log("skills/model_states", float(self.model.n_states), step)
            self.log("skills/model_pairs", float(self.model.pairs), step)
            self.log("skills/plan_iterations", float(target.iterations), step)
        return LevelSkills(
            [c.q for c in self.critics],
            [plan_table(obs, target, plan_heads) for _, _, plan_heads in jobs],
        )
