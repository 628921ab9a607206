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
bootstrapped targets are what the fit lacks; it also reports the critic's error on the exact
one-step values against the margin between the best node and the next. ``--critic KEY=VALUE``
gives that fresh critic other agent settings (``torso=embed``, ``hidden=[512,512]``), and
``--conv 16:1`` another convolution stack for its cnn torso (channels:stride, as
``benchmarks/torso_cost.py --conv``; the default is one 16-channel stride-2 convolution): whether
another network fits what this one does not. ``--every-node M`` trains it instead on every
node of the action set from M visited states other than the starts, each with its exact
outcome: whether a replay that held every node of the states it saw would rank the starts'.

    python benchmarks/replay_coverage.py --run <discover run> [--run ...] --out results/x.json
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import torch
import yaml
from omegaconf import OmegaConf

from lash_cli.agents.learner import Critic, Head, LinearSchedule, OffPolicyLearner, make_replay
from lash_cli.config.agent import DQNConfig
from lash_cli.config.env import EnvConfig
from lash_cli.core import networks
from lash_cli.core.errors import ConfigError
from lash_cli.envs import make_env
from lash_cli.runs import CHECKPOINT, read_checkpoint
from lash_cli.skills.dag import Skill, SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.purpose import EigenPurpose, PurposeReward
from lash_cli.skills.stats import GroundTruth, optimal_value, purpose
from lash_cli.skills.storage import load_dag
from skill_gap import POSITION, draw_starts, run_visits
from torso_cost import parse_conv

INTERACTIONS = ("pickup", "drop", "toggle")
REPLAY_SAMPLE = 4096  # replayed decisions on which a one-step critic's fit is measured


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


def level_purpose(dag: SkillDAG) -> tuple[list[Skill], EigenPurpose]:
    """The last level's skills in head order and their eigen-purpose, as the level trained."""
    skills = sorted((s for s in dag.skills if s.level == dag.n_levels), key=lambda s: s.head)
    eigen = EigenPurpose(
        dag.levels[-1].encoder,
        [s.eigenvector for s in skills],
        [s.sign for s in skills],
        [s.reward_scale for s in skills],
    )
    return skills, eigen


Conv = tuple[tuple[int, int], ...]


@contextmanager
def conv_stack(conv: Conv | None) -> Iterator[None]:
    """Networks built inside use ``conv`` as the cnn torso's convolutions (None: the default);
    the DAG's own networks, loaded outside, keep the stack they were trained with."""
    saved = networks.CONV
    networks.CONV = conv or saved
    try:
        yield
    finally:
        networks.CONV = saved


def train(
    dag: SkillDAG,
    agent: DQNConfig,
    experience: dict,
    horizon: int,
    updates: list[int],
    seed: int,
    conv: Conv | None = None,
) -> Iterator[tuple[int, Critic]]:
    """A critic of the last level's skills, ``horizon`` heads per skill, trained on the replay
    with the level's eigen-purposes; yields it after each number of ``updates``. With
    ``horizon=option_length`` it starts from the level's own trained critic, with 1 it is a
    fresh one-step regression of ``f(s') − f(s)`` (nothing bootstrapped), its torso's
    convolutions ``conv``."""
    level = dag.levels[-1]
    skills, eigen = level_purpose(dag)
    if len(level.networks) != 1 or not all(s.timed for s in skills):
        raise SystemExit("--refit and --one-step need skills.learner=timed, network=multihead")
    net = level.networks[0]
    with conv_stack(conv):
        critic = Critic(dag.spec, net.n_actions, len(skills) * horizon, agent, seed, horizon)
    if horizon == skills[0].option_length:
        critic.q.load_state_dict(net.state_dict())
        critic.target.load_state_dict(net.state_dict())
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
    predict: Callable[[Skill, np.ndarray], np.ndarray],
) -> dict[str, Any]:
    """Whether the greedy node of ``predict`` (a critic's one-step values of the skill's nodes)
    has the highest one-step purpose ``f(s') − f(s)`` at each start, split by whether the replay
    holds (start, an optimal node); and how far the predicted values are from the exact ones
    (root mean square over the nodes, less the mean error over them, which changes no ranking)
    against the margin between the best node and the best one that is not optimal and the
    spread between the best and the worst: where the error exceeds the margin, it cannot rank."""
    ok, hold, error, margin, spread, best_skill = [], [], [], [], [], []
    for skill in (s for s in dag.skills if s.level == dag.n_levels):
        value = purpose(dag, env, skill)
        for start in starts:
            s = truth.id(start)
            q = np.array([value(truth.states[truth.next(s, a)]) for a in range(skill.n_actions)])
            top = q >= q.max() - 1e-9
            obs = env.obs_of(start)
            predicted = predict(skill, obs)
            ok.append(bool(top[int(predicted.argmax())]))
            best_skill.append(not any(dag.is_primitive(int(a)) for a in np.flatnonzero(top)))
            hold.append(any(held[obs.tobytes(), a] for a in np.flatnonzero(top)))
            miss = predicted - q
            error.append(float(np.sqrt(np.mean((miss - miss.mean()) ** 2))))
            spread.append(float(q.max() - q.min()))
            if not top.all():
                margin.append(float(q.max() - q[~top].max()))
    o, h, k = np.array(ok), np.array(hold), np.array(best_skill)
    return {
        "decisions": len(o),
        "optimal": share(o),
        "held_share": share(h),
        "optimal_if_held": share(o[h]),
        "optimal_if_not_held": share(o[~h]),
        "best_is_skill": share(k),
        "optimal_if_best_is_skill": share(o[k]),
        "optimal_if_best_is_primitive": share(o[~k]),
        "rms_error": float(np.mean(error)),
        "median_margin": float(np.median(margin)) if margin else None,
        "mean_spread": float(np.mean(spread)),
    }


def replay_fit(
    dag: SkillDAG, experience: dict, q_one: Callable[[np.ndarray], np.ndarray], seed: int
) -> dict[str, float]:
    """How well ``q_one`` (one-step values, ``(n, skills, nodes)`` in head order) fits the
    exact one-step purpose of decisions the replay holds, the data it trained on: the root mean
    square error against the targets' standard deviation. A small error here and a large one
    at the starts is a fit that does not carry to the nodes the replay lacks."""
    filled = int(experience["position"][1])
    idx = np.random.default_rng(seed).choice(filled, size=min(REPLAY_SAMPLE, filled), replace=False)
    obs, nxt = experience["obs"][idx], experience["next_obs"][idx]
    _, eigen = level_purpose(dag)
    target = eigen.batch(nxt) - eigen.batch(obs)
    nodes = np.asarray(experience["action"][idx], np.int64)
    predicted = np.take_along_axis(q_one(obs), nodes[:, None, None], axis=2)[..., 0]
    primitive = np.array([dag.is_primitive(int(a)) for a in nodes])
    fit = {}
    for name, rows in (("", slice(None)), ("_primitive", primitive), ("_skill", ~primitive)):
        miss, y = predicted[rows] - target[rows], target[rows]
        fit[f"replay{name}_rms_error"] = float(np.sqrt(np.mean(miss**2))) if y.size else None
        fit[f"replay{name}_target_std"] = float(y.std()) if y.size else None
    return fit


def own_q_one(dag: SkillDAG, obs: np.ndarray) -> np.ndarray:
    """The level's own heads with one decision left, ``(n, skills, nodes)`` in head order."""
    skills, _ = level_purpose(dag)
    values = dag.levels[-1].networks[0].values(obs)
    return values[:, [s.q_head(1) for s in skills]]


def every_node(
    dag: SkillDAG,
    env: Any,
    truth: GroundTruth,
    visits: Counter,
    starts: list,
    n: int,
    agent: DQNConfig,
    seed: int,
) -> dict:
    """A replay's contents, as ``experience``, that holds every node of the last level's action
    set from each of ``n`` visited states other than the starts, with its exact outcome: the
    data a replay with complete node coverage of those states would hold."""
    others = Counter({s: c for s, c in visits.items() if s not in set(starts)})
    if len(others) < n:
        raise SystemExit(f"--every-node {n}: the run visited only {len(others)} other states")
    states = draw_starts(others, n, np.random.default_rng(seed + 1))
    n_nodes = dag.levels[-1].networks[0].n_actions
    replay = make_replay(agent.replace(buffer_size=len(states) * n_nodes), dag.spec)
    for state in states:
        s, obs = truth.id(state), env.obs_of(state)
        for node in range(n_nodes):
            replay.add(obs, node, 0.0, env.obs_of(truth.states[truth.next(s, node)]), False)
    return replay.state_dict()


def fresh_values(critic: Critic, order: list[int], skill: Skill, obs: np.ndarray) -> np.ndarray:
    """The one-step critic's values of ``skill``'s nodes (its heads in the skills' head order)."""
    return critic.q_values(obs)[0, order.index(skill.head)]


def coverage(
    run: Path,
    n: int,
    seed: int,
    updates: list[int] | None = None,
    fresh: list[int] | None = None,
    critic_overrides: dict[str, Any] | None = None,
    all_nodes: int = 0,
    conv: Conv | None = None,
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
        own = one_step(dag, env, truth, starts, held, lambda k, o: dag.skill_q(k.node, o, 1))
        own |= replay_fit(dag, experience, partial(own_q_one, dag), seed)
        result["one_step"] = {"own": own}
        order = sorted(s.head for s in dag.skills if s.level == dag.n_levels)
        fit = DQNConfig.parse({**agent.to_dict(), **(critic_overrides or {})}, "agent")
        result["one_step"]["critic"] = critic_overrides or {}
        data = experience
        if all_nodes:
            data = every_node(dag, env, truth, visits, starts, all_nodes, fit, seed)
            result["one_step"]["every_node_states"] = all_nodes
        for k, critic in train(dag, fit, data, 1, fresh, seed, conv):
            predict = partial(fresh_values, critic, order)
            fitted = one_step(dag, env, truth, starts, held, predict)
            fitted |= replay_fit(dag, data, critic.q_values, seed)
            result["one_step"][str(k)] = fitted
    print(run, json.dumps(result))
    return result


def critic_settings(pairs: list[str]) -> dict[str, Any]:
    """``KEY=VALUE`` agent settings (values as YAML), checked as the agent group checks them."""
    settings: dict[str, Any] = {}
    for pair in pairs:
        key, eq, value = pair.partition("=")
        if not eq or key not in DQNConfig.__dataclass_fields__:
            raise SystemExit(f"--critic {pair!r}: expected KEY=VALUE with KEY an agent setting")
        settings[key] = yaml.safe_load(value)
    try:
        DQNConfig.of("dqn", **settings)
    except ConfigError as e:
        raise SystemExit(f"--critic: {e}") from None
    return settings


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", type=Path, action="append", required=True, help="a discover run")
    p.add_argument("--n", type=int, default=32, help="start states")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--refit", type=int, nargs="+", help="further updates of the level's critic")
    p.add_argument("--one-step", type=int, nargs="+", help="updates of a fresh one-step critic")
    p.add_argument(
        "--critic",
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help="agent settings of the fresh one-step critic (torso=embed, hidden=[512,512])",
    )
    p.add_argument(
        "--conv",
        type=parse_conv,
        metavar="C:S,...",
        help="the fresh one-step critic's convolutions, channels:stride (16:1)",
    )
    p.add_argument(
        "--every-node",
        type=int,
        default=0,
        metavar="M",
        help="train the one-step critic on every node from M visited states, not on the replay",
    )
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    overrides = critic_settings(args.critic)
    torch.set_num_threads(1)
    runs = {
        str(r): coverage(
            r, args.n, args.seed, args.refit, args.one_step, overrides, args.every_node, args.conv
        )
        for r in args.run
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    result = {"n": args.n, "seed": args.seed, "refit": args.refit, "one_step": args.one_step}
    result["critic"], result["every_node"] = overrides, args.every_node
    result["conv"] = None if args.conv is None else [list(c) for c in args.conv]
    result["runs"] = runs
    args.out.write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
