"""Time-aware skills (``skills.learner=timed``) against their exact ``Q_t``, head by head.

For each skill of a level and each number of decisions left ``t``: at uniformly drawn
reachable states, whether the head's greedy node is exactly optimal (``agree``), what it loses
(``regret``, in the skill's reward units) and its mean absolute error over all nodes (``err``),
against ``Q_t(s, n) = max over the remaining decisions of f(s_t) − f(s)``, computed by dynamic
programming on the deterministic world's outcomes. The one-step heads (``t=1``) are a pure
regression of the reward: where they disagree, the data did not cover the state.

``--offline`` instead trains a fresh time-aware critic of the same architecture on exact,
full-coverage level-1 data (every state × primitive, uniform) and reports the same per ``t``
after each number of updates: what the network can represent when data is not the limit.

    python benchmarks/skill_heads.py --run <discover run> --level 2 --out results/x.json
    python benchmarks/skill_heads.py --run <discover run> --offline --out results/y.json
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import OmegaConf

from lash_cli.agents.learner import Critic
from lash_cli.buffers import Batch
from lash_cli.config.agent import DQNConfig
from lash_cli.config.env import EnvConfig
from lash_cli.envs import enumerate_states, make_env
from lash_cli.skills.dag import SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.stats import GroundTruth, optimal_value, purpose
from lash_cli.skills.storage import load_dag


def _scores(q: np.ndarray, exact: np.ndarray) -> dict[str, float]:
    """``q``, ``exact``: ``(n, nodes)`` at the same states."""
    picked = np.take_along_axis(exact, q.argmax(-1)[:, None], -1)[:, 0]
    best = exact.max(-1)
    return {
        "agree": float(np.mean(picked >= best - 1e-6)),
        "regret": float(np.mean(best - picked)),
        "err": float(np.mean(np.abs(q - exact))),
    }


def heads(dag: SkillDAG, env_cfg: EnvConfig, level: int, n: int, seed: int) -> dict[str, Any]:
    env = make_env(env_cfg, reward_free=True, seed=seed)
    truth = GroundTruth(Walker(env, dag, max_node_steps=1000))
    graph = enumerate_states(env_cfg)
    assert graph is not None, "the world is too large to enumerate"
    picks = np.random.default_rng(seed).choice(graph.n_states, min(n, graph.n_states), False)
    out: dict[str, Any] = {}
    for s in (s for s in dag.skills if s.level == level):
        if not s.timed:
            raise SystemExit(f"{dag.node_name(s.node)} is not time-aware (skills.learner=timed)")
        value = purpose(dag, env, s)
        best = optimal_value(truth, value, s)
        per_t = {}
        for t in range(1, s.option_length + 1):
            q, exact = [], []
            for p in picks:
                state = graph.states[p]
                i = truth.id(state)
                nodes = range(s.n_actions)
                exact.append([best(truth.next(i, a), t - 1) - value(state) for a in nodes])
                q.append(dag.skill_q(s.node, env.obs_of(state), t))
            per_t[str(t)] = _scores(np.array(q), np.array(exact))
        out[dag.node_name(s.node)] = {"optimality": s.stats.get("optimality"), "heads": per_t}
    return out


def offline(dag: SkillDAG, env_cfg: EnvConfig, agent: DQNConfig, updates: list[int]) -> dict:
    graph = enumerate_states(env_cfg)
    assert graph is not None, "the world is too large to enumerate"
    skills = [s for s in dag.skills if s.level == 1]
    length = skills[0].option_length
    f = dag.eigenvectors(1, graph.obs)
    vals = np.stack([s.sign / s.reward_scale * f[:, s.eigenvector - 1] for s in skills], 1)
    n_states, n_actions = graph.next_state.shape
    exact = np.zeros((length + 1, n_states, len(skills), n_actions))
    v = np.zeros((n_states, len(skills)))
    for t in range(1, length + 1):
        exact[t] = (vals[graph.next_state] - vals[:, None] + v[graph.next_state]).transpose(0, 2, 1)
        v = exact[t].max(-1)
    critic = Critic(dag.spec, n_actions, len(skills) * length, agent, 0, horizon=length)
    rng = np.random.default_rng(0)
    b = agent.batch_size
    out: dict[str, Any] = {}
    for step in range(1, max(updates) + 1):
        s = rng.integers(n_states, size=b)
        a = rng.integers(n_actions, size=b)
        s2 = graph.next_state[s, a]
        zeros = np.zeros(b, np.float32)
        batch = Batch(graph.obs[s], a, zeros[:, None], graph.obs[s2], zeros, zeros + 1)
        critic.update(batch, (vals[s2] - vals[s]).astype(np.float32))
        if step in updates:
            q = critic.q_values(graph.obs).reshape(n_states, len(skills), length, n_actions)
            out[str(step)] = {
                str(t): _scores(
                    q[:, :, t - 1].reshape(-1, n_actions), exact[t].reshape(-1, n_actions)
                )
                for t in range(1, length + 1)
            }
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--run", type=Path, required=True, help="a lash discover run folder")
    p.add_argument("--level", type=int, default=1)
    p.add_argument("--states", type=int, default=40, help="uniformly drawn reachable states")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--offline", action="store_true", help="train on exact level-1 data instead")
    p.add_argument("--updates", type=int, nargs="+", default=[1500, 6000, 12000, 24000])
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    torch.set_num_threads(1)
    cfg = OmegaConf.to_container(OmegaConf.load(args.run / "config.yaml"), resolve=True)
    assert isinstance(cfg, dict)
    env_cfg = EnvConfig.parse(cfg["env"], "env")
    dag = load_dag(args.run / "dag")
    if args.offline:
        agent = DQNConfig.parse(cfg["agent"], "agent")
        result: dict[str, Any] = {"offline": offline(dag, env_cfg, agent, args.updates)}
    else:
        skills = heads(dag, env_cfg, args.level, args.states, args.seed)
        result = {"level": args.level, "skills": skills}
    result = {"run": str(args.run), "states": args.states, **result}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2))
    print(json.dumps(result, indent=1)[:4000])


if __name__ == "__main__":
    main()
