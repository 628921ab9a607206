"""A task solved by planning on the outcome model of the task phase (``solve.mode=planned``).

The default path keys its skills and its explorer on the exact observation (a deterministic
world, a Markov observation): there a reward seen once can be planned for exactly. This agent
records every decision's outcome and reward, and its greedy policy is value iteration's on
them (SMDP, ``gamma**k`` per decision of ``k`` steps). Before any reward is seen every decision
ties, so it walks uniformly over the action set; once the reward is found the plan leads back to
it from every state the model holds. It learns nothing that generalises: a state never seen
gets a uniform decision. The DQN learner of ``solve.mode=dqn`` is the method of the paper."""

from __future__ import annotations

import numpy as np

from lash_cli.agents.learner import LinearSchedule
from lash_cli.core.decisions import Outcome
from lash_cli.core.spaces import ObsSpec
from lash_cli.core.state import State
from lash_cli.skills.model import OutcomeModel, value_iteration

REPLAN_GROWTH = 0.02
"""Plan again once the model knows this share more (state, decision) pairs than at the last
plan, or at once when a reward, a terminal state or a changed outcome is new: a plan a few new
pairs old misses only paths through those pairs."""


class PlannedAgent:
    """Greedy on value iteration over the model's recorded outcomes and rewards; ε-greedy with
    the task schedule, uniform over the action set."""

    updates = 0
    TOL = 1e-6

    def __init__(
        self,
        spec: ObsSpec,
        n_actions: int,
        gamma: float,
        epsilon: LinearSchedule,
        rng: np.random.Generator,
    ) -> None:
        self.n_actions, self.gamma, self.epsilon, self.rng = n_actions, gamma, epsilon, rng
        self.model = OutcomeModel(spec)
        self.reward = np.zeros((0, n_actions))
        self.rewarded = 0  # pairs whose recorded reward is not 0
        self.q: np.ndarray | None = None
        self._planned_for: tuple[int, int, int, int] | None = None

    def act(self, obs: np.ndarray, step: int) -> int:
        return self.greedy(obs, self.epsilon(step))

    def greedy(self, obs: np.ndarray, epsilon: float) -> int:
        if self.rng.random() < epsilon:
            return int(self.rng.integers(self.n_actions))
        q = self.plan()
        state = self.model.get(obs)
        if q is None or state is None or state >= len(q):
            return int(self.rng.integers(self.n_actions))
        row = q[state]
        return int(self.rng.choice(np.flatnonzero(row >= row.max() - 1e-12)))

    def observe(self, obs: np.ndarray, action: int, out: Outcome, step: int) -> None:
        self.model.record(obs, action, out.obs, out.steps, out.reward, out.terminated)
        state = self.model.get(obs)
        assert state is not None
        if state >= len(self.reward):
            grown = np.zeros((max(2 * len(self.reward), state + 1, 64), self.n_actions))
            grown[: len(self.reward)] = self.reward
            self.reward = grown
        if self.reward[state, action] != out.reward:
            self.rewarded += int(out.reward != 0) - int(self.reward[state, action] != 0)
            self.reward[state, action] = out.reward

    def plan(self) -> np.ndarray | None:
        """``(S, N)`` planned Q; None while no reward was seen (every decision ties at 0)."""
        if not self.rewarded:
            return None
        m = self.model
        now = (m.pairs, m.changes, m.terminals, self.rewarded)
        last = self._planned_for
        stale = last is None or now[1:] != last[1:] or m.pairs > last[0] * (1 + REPLAN_GROWTH)
        if stale:
            nxt, steps = m.tables(self.n_actions)
            reward = np.zeros(nxt.shape)
            known = min(len(nxt), len(self.reward))
            reward[:known] = self.reward[:known]
            horizon = int(np.ceil(np.log(self.TOL) / np.log(self.gamma))) if self.gamma < 1 else 0
            q, _ = value_iteration(
                nxt,
                steps,
                self.gamma,
                reward=reward[None],
                unknown=0.0,
                tol=self.TOL,
                max_iterations=horizon or 10 * len(nxt) + 1,
            )
            self.q, self._planned_for = q[0], now
        return self.q

    def values(self, obs: np.ndarray) -> np.ndarray | None:
        """``V(s)`` per observation: the planned best, 0 where the model holds none."""
        q = self.plan()
        out = np.zeros(len(obs))
        for i, o in enumerate(obs):
            state = self.model.get(o)
            if q is not None and state is not None and state < len(q):
                out[i] = q[state].max()
        return out

    def state_dict(self) -> State:
        """The model, the rewards and the plan in use: a plan is kept until the model has grown
        by ``REPLAN_GROWTH``, so a resumed run must act on the same, possibly older, plan."""
        n = self.model.n_states
        state = {"model": self.model.state_dict(), "reward": self.reward[:n].copy()}
        if self.q is not None and self._planned_for is not None:
            state["plan"] = {"q": self.q.copy(), "planned_for": list(self._planned_for)}
        return state

    def load_state_dict(self, state: State) -> None:
        self.model.load_state_dict(state["model"])
        self.reward = np.asarray(state["reward"], np.float64).reshape(-1, self.n_actions)
        self.rewarded = int((self.reward != 0).sum())
        self.q, self._planned_for = None, None
        if "plan" in state:
            plan = state["plan"]
            self.q = np.asarray(plan["q"], np.float64).reshape(-1, self.n_actions)
            a, b, c, d = (int(v) for v in plan["planned_for"])
            self._planned_for = (a, b, c, d)
