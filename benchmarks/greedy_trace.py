"""What a finished task run's final policy does: its greedy decisions from the start, with the
Q values of the best few, from the run folder's last checkpoint.

A final policy that fails while its training episodes succeeded is often a loop: a decision
that leaves the state as it was, picked again and again because its value is within the
approximation error of the best one. This prints the decisions, whether each changed the
observation, and the Q values that chose them; then the success of ``--episodes`` episodes at
ε = 0 and at the run's ``train.eval_epsilon``.

    python benchmarks/greedy_trace.py outputs/solve/<run> --decisions 8
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from lash_cli.agents.dceo import DCEOAgent
from lash_cli.agents.task import DQNAgent
from lash_cli.config import defaults
from lash_cli.config.task import TaskRunConfig
from lash_cli.envs import make_env
from lash_cli.runs import CHECKPOINT, read_checkpoint
from lash_cli.skills.dag import SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.explore import DirectedAgent
from lash_cli.skills.locate import locate_dag
from lash_cli.skills.storage import load_dag
from lash_cli.tasks import action_set, build_agent, evaluate_policy


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", type=Path, help="a solve or baseline run folder with its checkpoint")
    p.add_argument("--decisions", type=int, default=8, help="greedy decisions to print")
    p.add_argument("--top", type=int, default=4, help="Q values printed per decision")
    p.add_argument("--episodes", type=int, default=50, help="episodes per ε")
    args = p.parse_args()

    plain = yaml.safe_load((args.run / "config.yaml").read_text())
    # a run made before an agent key existed ran as that key's default
    plain["agent"] = {**defaults("agent/dqn"), **plain["agent"]}
    if not (args.run / CHECKPOINT).is_file():
        raise SystemExit(f"{args.run} has no {CHECKPOINT}: run it to the end first")
    state = read_checkpoint(args.run / CHECKPOINT)
    cfg = locate_dag(TaskRunConfig.from_mapping(plain))
    # evaluate_policy's env, so the trace starts where its episodes do
    env = make_env(
        cfg.env, reward_free=False, seed=cfg.seed + 10_000, max_states=cfg.quality.max_states
    )
    if cfg.dag is not None:
        dag = load_dag(cfg.dag)
    else:
        dag = SkillDAG(env.spec_dict(), env.action_names, env.state_fields, env.obs_spec)
    actions = action_set(dag, cfg.actions, cfg.dag_levels)
    agent = build_agent(cfg, env, dag, len(actions), np.random.default_rng(0), lambda *a: None)
    agent.load_state_dict(state["agent"])
    if isinstance(agent, DirectedAgent):  # solve.explore=frontier: the learner is its agent's
        agent = agent.agent
    if not isinstance(agent, (DQNAgent, DCEOAgent)):
        raise SystemExit(f"{args.run} is a {cfg.method} run: its policy has no Q values")
    names = [dag.node_name(a) for a in actions]

    walker = Walker(env, dag, max_node_steps=cfg.train.max_node_steps)
    for t in range(args.decisions):
        values = agent.learner.critic.q_values(walker.obs[None])[0, 0]
        best = np.argsort(-values)[: args.top]
        before = walker.obs.copy()
        out = walker.run(actions[int(best[0])])
        stayed = bool(np.array_equal(before, out.obs)) and not out.terminated
        picked = " ".join(f"{names[i]}={values[i]:.3f}" for i in best)
        print(f"{t}: {picked}  -> {out.steps} steps, reward {out.reward:g}, stayed {stayed}")
        if out.terminated:
            break
    for epsilon in sorted({0.0, cfg.train.eval_epsilon}):
        train = cfg.train.replace(eval_episodes=args.episodes, eval_epsilon=epsilon)
        evaluation, _ = evaluate_policy(cfg.replace(train=train), dag, actions, agent)
        successes = round(evaluation["success_rate"] * args.episodes)
        print(f"ε={epsilon}: {successes}/{args.episodes} episodes solved")


if __name__ == "__main__":
    main()
