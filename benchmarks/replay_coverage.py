"""Whether a deep skill's wrong decisions are ones its replay never showed it.

The DQN skill learners train on the run's experience replay (``skills.memory=run``); the
run's checkpoint holds that replay as it was at the end of the last level's skill phase, so
this looks at the last level, whose heads trained on exactly that replay. Two measurements:

- what the replay holds: the share of its decisions that are interaction primitives
  (pickup, drop, toggle), and the share that changed an object (what is carried, a door's
  state or an object's place);
- at each decision of each skill run from start states drawn from the run's visits (as
  ``benchmarks/skill_gap.py`` draws them), whether the skill picked a node of the highest
  exact value, split by whether the replay holds the decision (this state, an optimal node)
  at all and by whether every optimal node changes an object. If decisions the replay holds
  are picked right and the others are not, the data is what limits the skills; if both are
  wrong alike, the critic's fit is.

``--refit N [M ...]`` then goes on training the level's critic on that same replay, relabelled
with the same eigen-purposes and config (a fresh Adam), and measures again after ``N``, ``M``,
... further updates: whether more optimisation on the same data fits what it holds.
``--one-step N`` trains a fresh critic with one head per skill and nothing bootstrapped (its
target is the one-step ``f(s') − f(s)`` alone) on the same replay, and compares its greedy node
at the starts with the level's own head with one decision left: whether the horizon and the
bootstrapped targets are what the fit lacks.

    python benchmarks/replay_coverage.py --run <discover run> [--run ...] --out results/x.json
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from collections.abc import Callable, Iterator
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import OmegaConf

from lash_cli.agents.learner import Critic, Head, LinearSchedule, OffPolicyLearner, make_replay
from lash_cli.config.agent import DQNConfig
from lash_cli.config.env import EnvConfig
from lash_cli.envs import make_env
from lash_cli.runs import CHECKPOINT, read_checkpoint
from lash_cli.skills.dag import Skill, SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.purpose import EigenPurpose, PurposeReward
from lash_cli.skills.stats import GroundTruth, optimal_value, purpose
from lash_cli.skills.storage import load_dag
from skill_gap import POSITION, draw_starts, run_visits

INTERACTIONS = ("pickup", "drop", "toggle")


def share(mask: np.ndarray) -> float | None:
    return float(mask.mean()) if mask.size else None


def replay_contents(
    dag: SkillDAG, experience: dict, state_of: dict[bytes, tuple], objects: list[int]
) -> tuple[dict[str, Any], Counter]:
    """What the replay holds, and how often it holds each (observation, node)."""
    filled = int(experience["position"][1])
    nodes = np.asarray(experience["action"][:filled], np.int64)
    held: Counter = Counter()
    moved, known = [], 0
    pairs = zip(experience["obs"][:filled], experience["next_obs"][:filled], nodes, strict=True)
    for o, o2, node in pairs:
        held[o.tobytes(), int(node)] += 1
        s, s2 = state_of.get(o.tobytes()), state_of.get(o2.tobytes())
        if s is not None and s2 is not None:
            known += 1
            moved.append(any(s[i] != s2[i] for i in objects))
    names = dag.primitive_names
    interacts = np.array([dag.is_primitive(a) and names[a] in INTERACTIONS for a in nodes])
    primitive = np.array([dag.is_primitive(a) for a in nodes])
    return {
        "replay_decisions": filled,
        "replay_primitive": share(primitive),
        "replay_interaction": share(interacts),
        "replay_interaction_of_primitive": share(interacts[primitive]),
        "replay_states_known": known / max(1, filled),
        "replay_changes_object": share(np.array(moved, bool)),
    }, held


def decisions(
    dag: SkillDAG, env: Any, truth: GroundTruth, starts: list, held: Counter, objects: list[int]
) -> dict[str, Any]:
    """The last level's skills from ``starts``: their decisions against the exact optimum."""
    rows: list[tuple[bool, bool, bool, bool, float]] = []
    # (optimal, held, every optimal node changes an object, one decision left, regret as a share
    # of the decision's spread: 0 at an optimal node, 1 at the worst)
    for skill in (s for s in dag.skills if s.level == dag.n_levels):
        best = optimal_value(truth, purpose(dag, env, skill), skill)
        actions = range(skill.n_actions)
        for start in starts:
            s = truth.id(start)
            for made in range(skill.option_length):
                left = skill.option_length - made
                state = truth.states[s]
                q = np.array([best(truth.next(s, a), left - 1) for a in actions])
                top = [a for a in actions if q[a] >= q.max() - 1e-9]
                obs = env.obs_of(state)
                changes = all(
                    any(truth.states[truth.next(s, a)][i] != state[i] for i in objects) for a in top
                )
                chosen = dag.greedy_action(skill.node, obs, left)
                held_top = any(held[obs.tobytes(), a] for a in top)
                spread = q.max() - q.min()
                relative = (q.max() - q[chosen]) / spread if spread > 0 else 0.0
                rows.append((chosen in top, held_top, changes, left == 1, relative))
                s = truth.next(s, chosen)
    ok, hold, change, last = (np.array(c, bool) for c in list(zip(*rows, strict=True))[:4])
    regret = np.array([r[4] for r in rows])

    def mean(mask: np.ndarray) -> float | None:
        return float(regret[mask].mean()) if mask.any() else None

    def optimal(mask: np.ndarray) -> dict[str, Any]:
        return {
            "decisions": int(mask.sum()),
            "optimal": share(ok[mask]),
            "held_share": share(hold[mask]),
            "optimal_if_held": share(ok[mask & hold]),
            "optimal_if_not_held": share(ok[mask & ~hold]),
            "regret_if_held": mean(mask & hold),
            "regret_if_not_held": mean(mask & ~hold),
        }

    def split(mask: np.ndarray) -> dict[str, Any]:
        return {
            "all": optimal(mask),
            "optimum_changes_object": optimal(mask & change),
            "optimum_moves_only": optimal(mask & ~change),
        }

    return {"every_decision": split(np.ones_like(ok)), "one_decision_left": split(last)}


def train(
    dag: SkillDAG, agent: DQNConfig, experience: dict, horizon: int, updates: list[int], seed: int
) -> Iterator[tuple[int, Critic]]:
    """A critic of the last level's skills, ``horizon`` heads per skill, trained on the replay
    with the level's eigen-purposes; yields it after each number of ``updates``. With
    ``horizon=option_length`` it starts from the level's own trained critic, with 1 it is a
    fresh one-step regression of ``f(s') − f(s)`` (nothing bootstrapped)."""
    level = dag.levels[-1]
    skills = sorted((s for s in dag.skills if s.level == dag.n_levels), key=lambda s: s.head)
    if len(level.networks) != 1 or not all(s.timed for s in skills):
        raise SystemExit("--refit and --one-step need skills.learner=timed, network=multihead")
    net = level.networks[0]
    critic = Critic(dag.spec, net.n_actions, len(skills) * horizon, agent, seed, horizon)
    if horizon == skills[0].option_length:
        critic.q.load_state_dict(net.state_dict())
        critic.target.load_state_dict(net.state_dict())
    eigen = EigenPurpose(
        level.encoder,
        [s.eigenvector for s in skills],
        [s.sign for s in skills],
        [s.reward_scale for s in skills],
    )
    replay = make_replay(agent, dag.spec)
    replay.load_state_dict(experience)
    heads = {"skills": Head(critic, PurposeReward(eigen, slice(None)))}
    rng = np.random.default_rng(seed)
    learner = OffPolicyLearner(heads, replay, agent, LinearSchedule(0, 0, 1), max(updates), rng)
    done = 0
    for n in sorted(updates):
        for _ in range(n - done):
            learner.learn(done)
            done += 1
        yield n, critic


def refit(
    run: Path, agent: DQNConfig, experience: dict, updates: list[int], seed: int
) -> Iterator[tuple[int, SkillDAG]]:
    """The DAG with its last level's critic trained ``updates`` more steps on the replay."""
    dag = load_dag(run / "dag")
    for n, critic in train(dag, agent, experience, dag.skills[-1].option_length, updates, seed):
        fitted = load_dag(run / "dag")
        fitted.levels[-1].networks[0].load_state_dict(critic.q.state_dict())
        fitted.levels[-1].networks[0].eval()
        yield n, fitted


def one_step(
    dag: SkillDAG,
    env: Any,
    truth: GroundTruth,
    starts: list,
    held: Counter,
    choose: Callable[[Skill, np.ndarray], int],
) -> dict[str, Any]:
    """Whether ``choose`` picks a node of the highest one-step purpose ``f(s') − f(s)`` at
    each start, split by whether the replay holds (start, an optimal node)."""
    ok, hold = [], []
    for skill in (s for s in dag.skills if s.level == dag.n_levels):
        value = purpose(dag, env, skill)
        for start in starts:
            s = truth.id(start)
            q = np.array([value(truth.states[truth.next(s, a)]) for a in range(skill.n_actions)])
            top = [a for a in range(skill.n_actions) if q[a] >= q.max() - 1e-9]
            obs = env.obs_of(start)
            ok.append(choose(skill, obs) in top)
            hold.append(any(held[obs.tobytes(), a] for a in top))
    o, h = np.array(ok), np.array(hold)
    return {
        "decisions": len(o),
        "optimal": share(o),
        "held_share": share(h),
        "optimal_if_held": share(o[h]),
        "optimal_if_not_held": share(o[~h]),
    }


def fresh_choice(critic: Critic, order: list[int], skill: Skill, obs: np.ndarray) -> int:
    """The one-step critic's greedy node for ``skill`` (its heads in the skills' head order)."""
    return int(critic.q_values(obs)[0, order.index(skill.head)].argmax())


def coverage(
    run: Path, n: int, seed: int, updates: list[int] | None = None, fresh: list[int] | None = None
) -> dict[str, Any]:
    cfg = OmegaConf.to_container(OmegaConf.load(run / "config.yaml"), resolve=True)
    assert isinstance(cfg, dict)
    env_cfg = EnvConfig.parse(cfg["env"], "env")
    agent = DQNConfig.parse(cfg["agent"], "agent")
    dag = load_dag(run / "dag")
    env = make_env(env_cfg, reward_free=True, seed=seed)
    truth = GroundTruth(Walker(env, dag, max_node_steps=1000))
    objects = [i for i, f in enumerate(dag.state_fields) if f not in POSITION]
    visits = run_visits(run)
    state_of = {env.obs_of(s).tobytes(): s for s in visits}
    experience = read_checkpoint(run / CHECKPOINT)["experience"]
    result, held = replay_contents(dag, experience, state_of, objects)

    rng = np.random.default_rng(seed)
    starts = draw_starts(visits, n, rng)
    result |= {"level": dag.n_levels, "starts": len(starts)}
    result |= decisions(dag, env, truth, starts, held, objects)
    if updates:
        result["refit"] = {
            str(k): decisions(fitted, env, truth, starts, held, objects)
            for k, fitted in refit(run, agent, experience, updates, seed)
        }
    if fresh:
        own = one_step(dag, env, truth, starts, held, lambda k, o: dag.greedy_action(k.node, o, 1))
        result["one_step"] = {"own": own}
        order = sorted(s.head for s in dag.skills if s.level == dag.n_levels)
        for k, critic in train(dag, agent, experience, 1, fresh, seed):
            choose = partial(fresh_choice, critic, order)
            result["one_step"][str(k)] = one_step(dag, env, truth, starts, held, choose)
    print(run, json.dumps(result))
    return result


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", type=Path, action="append", required=True, help="a discover run")
    p.add_argument("--n", type=int, default=32, help="start states")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--refit", type=int, nargs="+", help="further updates of the level's critic")
    p.add_argument("--one-step", type=int, nargs="+", help="updates of a fresh one-step critic")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    torch.set_num_threads(1)
    runs = {str(r): coverage(r, args.n, args.seed, args.refit, args.one_step) for r in args.run}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    result = {"n": args.n, "seed": args.seed, "refit": args.refit, "one_step": args.one_step}
    result["runs"] = runs
    args.out.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
