"""How good is a learned skill? Ground truth from the deterministic model.

From sampled start states, run the skill and measure the eigen-purpose it achieved, next to
(a) a uniform random walk of the same number of decisions over its action set and (b) the exact
optimum over all ``option_length``-decision sequences of its action set, computed by dynamic
programming on node outcomes (every node, lower skills included, is deterministic here).
Gains are in the skill's reward units (about one unit per primitive step along f_e, or per
decision of its level's longest nodes with ``skills.reward_unit=decision``). Also
counts what a skill does in the world: changing room on FourRooms, picking up the key and
opening the door on DoorKey."""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from lash_cli.core.spaces import ObsSpec
from lash_cli.envs.build import World
from lash_cli.skills.dag import Skill, SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.model import OutcomeModel

State = tuple[int, ...]


class GroundTruth:
    """What running a node from a fresh episode at a state does: the deterministic world's
    truth, found by teleporting there once and kept in an
    :class:`~lash_cli.skills.model.OutcomeModel` of its own (never the run's: teleporting to a
    state is not exploring it). Its "observations" are the tabular states themselves, so it is
    exact also where the agent's observation aliases states (egocentric views)."""

    def __init__(self, walker: Walker) -> None:
        self.walker = walker
        fields = len(walker.dag.state_fields)
        self.model = OutcomeModel(ObsSpec((fields,), "int64"))
        self.states: list[State] = []  # tabular state of each model index

    def id(self, state: State) -> int:
        s = self.model.intern(np.asarray(state, np.int64))
        if s == len(self.states):
            self.states.append(state)
        return s

    def next(self, s: int, node: int) -> int:
        """The model index of the state ``node`` leads to from model state ``s``."""
        found = self.model.next_of(s, node)
        if found >= 0:
            return found
        self.walker.teleport(self.states[s])
        out = self.walker.run(node)
        s2 = self.id(out.state)
        self.model.add(self.model.observations()[s], node, self.model.observations()[s2], out.steps)
        return s2


def purpose(dag: SkillDAG, env: World, skill: Skill) -> Callable[[State], float]:
    """The skill's eigen-purpose at a tabular state, in its reward units (memoised)."""
    weight = skill.sign / skill.reward_scale
    memo: dict[State, float] = {}

    def value(state: State) -> float:
        if state not in memo:
            f = dag.eigenvectors(skill.level, env.obs_of(state)[None])[0, skill.eigenvector - 1]
            memo[state] = weight * float(f)
        return memo[state]

    return value


def optimal_value(
    truth: GroundTruth, value: Callable[[State], float], skill: Skill
) -> Callable[[int, int], float]:
    """``V(s, t)``: the best ``value(s_t)`` over ``t``-decision sequences of ``skill``'s action
    set from ground-truth state index ``s`` (exact, by memoised DP)."""
    memo: dict[tuple[int, int], float] = {}

    def best(s: int, left: int) -> float:
        if left == 0:
            return value(truth.states[s])
        if (s, left) not in memo:
            memo[(s, left)] = max(best(truth.next(s, a), left - 1) for a in range(skill.n_actions))
        return memo[(s, left)]

    return best


def _room(state: State, size: int) -> tuple[bool, bool]:
    return state[0] > size // 2, state[1] > size // 2


def _object_effects(
    fields: Sequence[str], starts: Sequence[State], ends: Sequence[State]
) -> dict[str, float]:
    """Shares of starts from which a skill picked something up (among starts carrying nothing)
    and opened a door (among starts with a closed door)."""
    carry = fields.index("carrying")
    doors = [i for i, f in enumerate(fields) if f.startswith("door")]
    empty = [k for k, st in enumerate(starts) if st[carry] == 0]
    closed = [k for k, st in enumerate(starts) if any(st[i] > 0 for i in doors)]

    def opened(k: int) -> bool:  # a door state: 0 open, 1 closed, 2 locked, -1 none (a pool)
        return any(starts[k][i] > 0 and ends[k][i] == 0 for i in doors)

    return {
        "picks_up": float(np.mean([ends[k][carry] > 0 for k in empty])) if empty else float("nan"),
        "opens_door": float(np.mean([opened(k) for k in closed])) if closed else float("nan"),
    }


def skill_stats(
    env: World,
    dag: SkillDAG,
    starts: Sequence[State],
    max_node_steps: int,
    rng: np.random.Generator,
    skills: Sequence[Skill] | None = None,
) -> dict[int, dict[str, float]]:
    """Per skill node: mean gain of the skill, of a random walk and of the exact optimum, mean
    primitive steps, and the share of starts it changed room / picked up the key / opened the
    door from (where those apply)."""
    walker = Walker(env, dag, max_node_steps=max_node_steps)
    outcomes = GroundTruth(Walker(env, dag, max_node_steps=max_node_steps))
    fields = dag.state_fields
    out: dict[int, dict[str, float]] = {}
    for s in skills if skills is not None else dag.skills:
        value = purpose(dag, env, s)
        optimum = optimal_value(outcomes, value, s)
        gains, random_gains, best, steps, ends = [], [], [], [], []
        for start in starts:
            walker.teleport(start)
            result = walker.run(s.node)
            gains.append(value(result.state) - value(start))
            steps.append(result.steps)
            ends.append(result.state)
            walker.teleport(start)
            last = start
            for _ in range(s.option_length):
                walk = walker.run(int(rng.integers(s.n_actions)))
                last = walk.state
                if walk.ended:
                    break
            random_gains.append(value(last) - value(start))
            best.append(optimum(outcomes.id(start), s.option_length) - value(start))
        g, r, b = np.array(gains), np.array(random_gains), np.array(best)
        stats = {
            "mean_gain": float(g.mean()),
            "random_gain": float(r.mean()),
            "optimal_gain": float(b.mean()),
            "optimality": float(g.sum() / b.sum()) if b.sum() > 0 else float("nan"),
            "mean_steps": float(np.mean(steps)),
        }
        if "carrying" in fields:  # any MiniGrid world: what the skill did to its objects
            stats.update(_object_effects(fields, starts, ends))
        elif "has_key" in fields:
            for name in ("has_key", "door_open"):
                i = fields.index(name)
                without = [k for k, st in enumerate(starts) if not st[i]]
                label = "picks_up_key" if name == "has_key" else "opens_door"
                stats[label] = (
                    float(np.mean([ends[k][i] for k in without])) if without else float("nan")
                )
        else:
            size = int(dag.env_spec["size"])
            changed = [_room(a, size) != _room(e, size) for a, e in zip(starts, ends, strict=True)]
            stats["changes_room"] = float(np.mean(changed))
        out[s.node] = stats
    return out
