"""The skill DAG: primitives are nodes ``0..P-1``; every skill is a node whose action set is all
nodes that existed before its level. A level holds its Laplacian encoder and its Q network(s)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from lash_cli.core.networks import Encoder, QNetwork
from lash_cli.core.spaces import ObsSpec, state_key


@dataclass
class Skill:
    """Eigenoption of one level: maximise ``sign · (f_e(s') − f_e(s))`` for ``option_length``
    decisions over the nodes ``0..n_actions-1``."""

    node: int
    level: int
    eigenvector: int  # 1-based index into f (f1 is the constant-like one, never a skill)
    sign: int  # +1 or -1
    n_actions: int
    option_length: int
    network: int  # index into the level's networks
    head: int  # head of that network
    reward_scale: float  # eigen-purpose rewards were divided by this
    stats: dict[str, float] = field(default_factory=dict)
    timed: bool = False  # its network holds option_length heads from ``head`` on, by decisions left
    reward_unit: float = 1.0  # the part of reward_scale from skills.reward_unit: L^(level-1) or 1

    def q_head(self, left: int | None = None) -> int:
        """The network head that chooses with ``left`` decisions of the option left (None: the
        option's first decision). A time-aware skill (``skills.learner=timed``) has one per
        ``left``: the best node with 2 decisions left is not the best with 5."""
        if not self.timed:
            return self.head
        return self.head + (self.option_length if left is None else left) - 1


@dataclass
class PlanTable:
    """Planned Q values of a network's skills at the states of the empirical model
    (``skills.learner=planned``): exact where the skill phase saw the state, so execution looks
    here first and asks the network only elsewhere."""

    obs: np.ndarray  # (S, *shape)
    q: np.ndarray  # (S, heads, n_actions), finite
    _rows: dict[bytes, int] = field(default_factory=dict, repr=False)

    def row(self, obs: np.ndarray) -> int | None:
        if not self._rows and len(self.obs):
            self._rows.update((state_key(o), i) for i, o in enumerate(self.obs))
        return self._rows.get(state_key(obs))


@dataclass
class Level:
    level: int
    encoder: Encoder
    networks: list[QNetwork]
    skills: list[int]  # node ids
    laplacian: dict[str, Any] = field(default_factory=dict)  # config and quality of this level
    plans: list[PlanTable] = field(default_factory=list)  # one per network, or none (DQN)


class SkillDAG:
    """Frozen skill library. Greedy choices of frozen skills are memoised per state
    (:func:`~lash_cli.core.spaces.state_key`), so executing deep skills costs a dict lookup."""

    def __init__(
        self,
        env_spec: dict[str, Any],
        primitive_names: tuple[str, ...],
        state_fields: tuple[str, ...],
        spec: ObsSpec,
    ) -> None:
        self.env_spec = env_spec
        self.primitive_names = tuple(primitive_names)
        self.state_fields = tuple(state_fields)
        self.spec = spec
        self.levels: list[Level] = []
        self.skills: list[Skill] = []
        self._q_memo: dict[tuple[int, int, bytes], np.ndarray] = {}
        self.env_steps: int | None = None  # reward-free env steps spent discovering it

    @property
    def n_primitives(self) -> int:
        return len(self.primitive_names)

    @property
    def n_nodes(self) -> int:
        return self.n_primitives + len(self.skills)

    @property
    def n_levels(self) -> int:
        return len(self.levels)

    def is_primitive(self, node: int) -> bool:
        return node < self.n_primitives

    def skill(self, node: int) -> Skill:
        return self.skills[node - self.n_primitives]

    def node_name(self, node: int) -> str:
        if self.is_primitive(node):
            return self.primitive_names[node]
        s = self.skill(node)
        return f"L{s.level}:f{s.eigenvector}{'+' if s.sign > 0 else '-'}"

    def add_level(self, level: Level, skills: list[Skill]) -> None:
        if level.level != self.n_levels + 1:
            raise ValueError(f"expected level {self.n_levels + 1}, got {level.level}")
        self.levels.append(level)
        self.skills.extend(skills)

    def up_to(self, levels: int) -> SkillDAG:
        """The DAG of levels 1..levels only (shares the frozen networks)."""
        dag = SkillDAG(self.env_spec, self.primitive_names, self.state_fields, self.spec)
        for level in self.levels[:levels]:
            dag.add_level(level, [s for s in self.skills if s.level == level.level])
        return dag

    def skill_q(self, node: int, obs: np.ndarray, left: int | None = None) -> np.ndarray:
        """Q values of a frozen skill over its action set with ``left`` decisions left (None:
        at its first decision), memoised: from its level's plan table where it holds the
        state, else from its network."""
        s = self.skill(node)
        head = s.q_head(left)
        key = (node, head, state_key(obs))
        q = self._q_memo.get(key)
        if q is None:
            level = self.levels[s.level - 1]
            row = level.plans[s.network].row(obs) if level.plans else None
            if row is not None:
                q = level.plans[s.network].q[row, head]
            else:
                q = level.networks[s.network].values(obs)[0, head]
            self._q_memo[key] = q
        return q

    def greedy_action(self, node: int, obs: np.ndarray, left: int | None = None) -> int:
        return int(self.skill_q(node, obs, left).argmax())

    def skill_values(self, obs: np.ndarray) -> np.ndarray:
        """``max_a Q_skill(s, a)`` for every skill, in node order (Alg. 2's selection signal),
        in one-step units whatever ``skills.reward_unit`` each level learned in."""
        return np.array([self.skill_q(s.node, obs).max() * s.reward_unit for s in self.skills])

    def eigenvectors(self, level: int, obs: np.ndarray) -> np.ndarray:
        """The level's representation ``f(s)``, shape ``(n, d)``."""
        return self.levels[level - 1].encoder.embed(obs)
