"""The task phase shared by `lash solve` and `lash baseline`: one loop, one evaluation, one
metrics contract.

A task run picks an action set of DAG nodes (primitives, skills, or both), lets an agent choose
among them for ``budget`` primitive env steps of the extrinsic task, then evaluates the learned
policy and writes metrics.json, figures and TensorBoard scalars (CleanRL's tag names)."""

from __future__ import annotations

import csv
import io
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import torch

from lash_cli.agents.dceo import DCEOAgent
from lash_cli.agents.learner import LinearSchedule, LogFn
from lash_cli.agents.rnd import RND
from lash_cli.agents.task import DQNAgent, RandomAgent, TaskAgent, task_schedule
from lash_cli.config.task import TaskRunConfig
from lash_cli.core.decisions import Outcome
from lash_cli.core.errors import ConfigError
from lash_cli.core.state import RandomState, Stateful
from lash_cli.envs import (
    StateGraph,
    World,
    enumerate_states,
    make_env,
    visited_states,
)
from lash_cli.report.figures import WorldMap, grid_figure, save_figure, visits_array
from lash_cli.runs import Run, RunLoop, atomic_write_text, flatten_config
from lash_cli.skills.cells import LatentCells, dag_cells
from lash_cli.skills.dag import SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.explore import DirectedAgent, ExplorerAgent
from lash_cli.skills.locate import discovery_of
from lash_cli.skills.model import OutcomeModel
from lash_cli.skills.planned_task import PlannedAgent
from lash_cli.skills.storage import load_dag


def action_set(dag: SkillDAG, actions: str, levels: int | None) -> list[int]:
    """DAG node ids the agent chooses among."""
    skills = [s.node for s in dag.skills if levels is None or s.level <= levels]
    primitives = list(range(dag.n_primitives))
    return {"augmented": primitives + skills, "options": skills, "primitives": primitives}[actions]


def build_agent(
    cfg: TaskRunConfig,
    env: World,
    dag: SkillDAG,
    n_actions: int,
    rng: np.random.Generator,
    log: LogFn,
) -> TaskAgent:
    spec = env.obs_spec
    value_range = cfg.env.return_range if cfg.agent.clip_targets else None
    consistent = cfg.agent.operator == "consistent"
    if cfg.method in ("random", "lash_random_walk"):
        return RandomAgent(n_actions, rng)
    schedule = task_schedule(cfg.train, cfg.budget)
    if cfg.mode == "planned":  # solve.mode=planned, baseline=frontier_planned
        planned = PlannedAgent(spec, n_actions, cfg.agent.gamma, schedule, rng)
        return directed(cfg, planned, dag, schedule, rng, planned.model)
    if cfg.method == "frontier":
        return ExplorerAgent(dag, rng)
    if cfg.method == "dceo":
        assert cfg.dceo is not None
        return DCEOAgent(
            spec,
            n_actions,
            cfg.dceo,
            cfg.agent,
            cfg.train,
            cfg.budget,
            cfg.seed,
            rng,
            log,
            value_range,
            consistent,
        )
    relabel = RND(spec, cfg.rnd, cfg.seed + 7, cfg.agent.torso) if cfg.rnd is not None else None
    dqn = DQNAgent(
        spec,
        n_actions,
        cfg.agent,
        cfg.train,
        cfg.budget,
        cfg.seed,
        rng,
        relabel,
        log,
        value_range,
        consistent,
    )
    return directed(cfg, dqn, dag, schedule, rng)


def directed(
    cfg: TaskRunConfig,
    agent: TaskAgent,
    dag: SkillDAG,
    schedule: LinearSchedule,
    rng: np.random.Generator,
    model: OutcomeModel | None = None,
) -> TaskAgent:
    """``agent``, with its ε-share of decisions the frontier explorer's where
    ``solve.explore=frontier`` (on ``model``, the agent's own, where it keeps one), or the
    frontier's over cells of the DAG's embedding where ``solve.explore=latent``; either with
    ``solve.uniform_share`` of those decisions uniform over the whole action set."""
    if cfg.explore == "epsilon":
        return agent
    cells = None
    if cfg.explore == "latent":
        cells = latent_cells(cfg, dag)
    return DirectedAgent(
        agent, dag.spec, dag.n_primitives, schedule, rng, model, cells, cfg.uniform_share
    )


def latent_cells(cfg: TaskRunConfig, dag: SkillDAG) -> LatentCells:
    """The cells of ``solve.latent`` (``baseline.latent``): the DAG's newest encoder's,
    checked against it, or an untrained encoder's where the DAG has no level (a baseline's)."""
    lat = cfg.latent
    assert lat is not None and lat.dims and lat.cell and lat.first_cell and lat.calibrate
    if dag.n_levels and lat.dims > dag.levels[-1].encoder.d - 1:
        raise ConfigError(
            f"solve.latent.dims={lat.dims} is invalid: the DAG's encoder has "
            f"{dag.levels[-1].encoder.d - 1} eigenvectors after the constant one"
        )
    return dag_cells(dag, lat.dims, lat.cell, lat.first_cell, lat.calibrate, cfg.seed)


def evaluate_policy(
    cfg: TaskRunConfig, dag: SkillDAG, actions: list[int], agent: TaskAgent
) -> tuple[dict[str, float], Walker]:
    """``train.eval_episodes`` episodes of the learned policy (ε = ``train.eval_epsilon``) on a
    separately seeded env: success rate and mean undiscounted return."""
    env = make_env(
        cfg.env, reward_free=False, seed=cfg.seed + 10_000, max_states=cfg.quality.max_states
    )
    walker = Walker(env, dag, max_node_steps=cfg.train.max_node_steps)
    successes = 0
    while walker.episodes < cfg.train.eval_episodes:
        out = walker.run(actions[agent.greedy(walker.obs, cfg.train.eval_epsilon)])
        successes += int(solved(out))
    returns = [r for _, r, _ in walker.episode_log]
    n = max(cfg.train.eval_episodes, 1)
    return {
        "episodes": cfg.train.eval_episodes,
        "epsilon": cfg.train.eval_epsilon,
        "success_rate": successes / n,
        "mean_return": float(np.mean(returns)) if returns else 0.0,
        "mean_length": float(np.mean([n for _, _, n in walker.episode_log])) if returns else 0.0,
    }, walker


def solved(out: Outcome) -> bool:
    """Whether a decision ended its episode by solving the task: an episode can also end
    without reward where the world says so (lava, a wrong object)."""
    return out.terminated and out.reward > 0


class Progress:
    """The task loop's counters, checkpointed with the run."""

    def __init__(self, checkpoint_every: int) -> None:
        self.first_success: int | None = None
        self.next_checkpoint = checkpoint_every

    def state_dict(self) -> dict[str, Any]:
        return {"first_success": self.first_success, "next_checkpoint": self.next_checkpoint}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.first_success, self.next_checkpoint = state["first_success"], state["next_checkpoint"]


def first_metrics(
    cfg: TaskRunConfig, env: World, dag: SkillDAG, actions: list[int], pretrain: int
) -> dict[str, Any]:
    """What metrics.json says from the start: the run, its task and its action set."""
    return {
        "schema_version": 1,
        "command": cfg.command,
        "method": cfg.method,
        "status": "running",
        "env": env.spec_dict(),
        "seed": cfg.seed,
        "budget": cfg.budget,
        "actions": cfg.actions,
        "mode": cfg.mode,
        "explore": cfg.explore,
        "uniform_share": cfg.uniform_share,
        "n_actions": len(actions),
        "action_names": [dag.node_name(a) for a in actions],
        "dag": str(cfg.dag) if cfg.dag is not None else None,
        "levels": cfg.dag_levels if cfg.dag is not None else 0,
        "pretrain_env_steps": pretrain,
        "discovery": None if cfg.dag is None else discovery_of(cfg.dag),
        "equal_total": None
        if cfg.equal_total_spec is None
        else {
            "dag": None if cfg.equal_total is None else str(cfg.equal_total),
            "discovery_env_steps": cfg.discovery_steps,
        },
    }


def run_task(cfg: TaskRunConfig, run: Run, config: Mapping[str, Any]) -> dict[str, Any]:
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    env = make_env(cfg.env, reward_free=False, seed=cfg.seed, max_states=cfg.quality.max_states)
    if cfg.dag is not None:
        dag = load_dag(cfg.dag)
    else:
        dag = SkillDAG(env.spec_dict(), env.action_names, env.state_fields, env.obs_spec)
    actions = action_set(dag, cfg.actions, cfg.dag_levels)
    agent = build_agent(cfg, env, dag, len(actions), rng, run.log)
    walker = Walker(env, dag, max_node_steps=cfg.train.max_node_steps, gamma=cfg.agent.gamma)
    pretrain = (dag.env_steps or 0) if cfg.dag is not None else 0
    metrics = first_metrics(cfg, env, dag, actions, pretrain)
    progress = Progress(max(1, cfg.budget // 10))
    parts: dict[str, Stateful] = {
        "agent": agent,
        "walker": walker,
        "random": RandomState(rng),
        "progress": progress,
    }
    loop = RunLoop(run, config, metrics)
    if cfg.resume:
        if loop.resume(parts) is None:
            run.console.print(f"resume=true: no checkpoint in {run.root}, starting at step 0")
        else:
            run.console.print(
                f"resumed {run.root} at env step {walker.env_steps:,}", soft_wrap=True
            )
    run.log_hparams(flatten_config(config))

    def so_far() -> dict[str, Any]:
        return _progress(walker, progress.first_success, pretrain)

    loop.stage = "task phase"
    with loop.guard(so_far, label=f"{cfg.method} "):
        # inside the guard: a signal just after metrics.json first appears is recorded in it;
        # after the resume check: a refused resume keeps the old file
        loop.write(status="running")
        train(cfg, run, loop, agent, walker, actions, progress, parts, so_far)
        train_seconds = time.time() - run.started
        run.log("charts/SPS", walker.env_steps / max(train_seconds, 1e-9), walker.env_steps)
        loop.stage = "evaluation"
        evaluation, eval_walker = evaluate_policy(cfg, dag, actions, agent)
        loop.metrics.update(so_far())
        loop.metrics.update(
            {
                "eval": evaluation,
                "final_success_rate": evaluation["success_rate"],
                "final_mean_return": evaluation["mean_return"],
                "updates": agent.updates,
                "train_seconds": train_seconds,
                "sps": walker.env_steps / max(train_seconds, 1e-9),
            }
        )
        if isinstance(agent, DCEOAgent):
            loop.metrics["options_started"] = agent.options_started
        if isinstance(agent, DirectedAgent) and agent.cells is not None:
            loop.metrics["latent_cells"] = agent.cells_seen()
        loop.stage = "figures"  # a signal here too leaves metrics.json saying "interrupted"
        write_figures(run, cfg, agent, walker, eval_walker, cfg.method)
    loop.write(status="complete", wall_seconds=time.time() - run.started)
    return loop.metrics


def train(
    cfg: TaskRunConfig,
    run: Run,
    loop: RunLoop,
    agent: TaskAgent,
    walker: Walker,
    actions: list[int],
    progress: Progress,
    parts: Mapping[str, Stateful],
    so_far: Callable[[], dict[str, Any]],
) -> None:
    """The task phase: ``budget`` env steps of act, run the node, observe, with episode
    scalars, env steps/s, and a checkpoint every tenth of the budget."""
    logged = len(walker.episode_log)
    sps_mark = (walker.env_steps, time.time())
    every = max(1, cfg.budget // 10)
    with run.phase(f"{cfg.method} {cfg.env.name} {cfg.env.task}", cfg.budget) as advance:
        advance(walker.env_steps)  # a resumed run starts part-way
        while walker.env_steps < cfg.budget:
            obs, before = walker.obs, walker.env_steps
            a = agent.act(obs, before)
            out = walker.run(actions[a])
            agent.observe(obs, a, out, walker.env_steps)
            if solved(out) and progress.first_success is None:
                progress.first_success = walker.env_steps
            for step, ret, length in walker.episode_log[logged:]:
                run.log("charts/episodic_return", ret, step)
                run.log("charts/episodic_length", length, step)
            logged = len(walker.episode_log)
            if walker.env_steps - sps_mark[0] >= 1000:
                now = time.time()
                sps = (walker.env_steps - sps_mark[0]) / max(now - sps_mark[1], 1e-9)
                run.log("charts/SPS", sps, walker.env_steps)
                sps_mark = (walker.env_steps, now)
            if walker.env_steps >= progress.next_checkpoint:  # resume=true continues from here
                progress.next_checkpoint += every
                loop.checkpoint(parts)
                run.write_metrics({**loop.metrics, **so_far()})
            advance(walker.env_steps - before)


def _progress(walker: Walker, first_success: int | None, pretrain: int) -> dict[str, Any]:
    log = walker.episode_log
    return {
        "success": first_success is not None,
        "first_success_step": first_success,
        "first_success_step_total": None if first_success is None else first_success + pretrain,
        "env_steps": walker.env_steps,
        "episodes": len(log),
        "successful_episodes": int(sum(r > 0 for _, r, _ in log)),
        "curve": {
            "step": [s for s, _, _ in log],
            "return": [r for _, r, _ in log],
            "length": [n for _, _, n in log],
        },
    }


def visitation_csv(graph: StateGraph, columns: Mapping[str, np.ndarray]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*graph.fields, *columns])
    for i, row in enumerate(graph.table()):
        w.writerow([*row.tolist(), *(int(c[i]) for c in columns.values())])
    return buf.getvalue()


def write_figures(
    run: Run,
    cfg: TaskRunConfig,
    agent: TaskAgent,
    walker: Walker,
    eval_walker: Walker,
    method: str,
) -> None:
    """value_function.png (agents with Q), visitation.png (training), visitation_eval.png, and
    visitation.csv, over every reachable state (over the states visited where the world is too
    large to enumerate); each figure also goes to TensorBoard."""
    import matplotlib.pyplot as plt

    graph = enumerate_states(cfg.env, cfg.quality.max_states)
    if graph is None:
        graph = visited_states(walker.env, walker.visits + eval_walker.visits)
    world = WorldMap.of(walker.env)
    figures = {}
    values = agent.values(graph.obs)
    if values is not None:
        figures["value_function"] = grid_figure(
            graph, values, world, title=f"{method}: max_a Q(s, a)", reduce="max", label="value"
        )
    train_visits = visits_array(graph, walker.visits)
    eval_visits = visits_array(graph, eval_walker.visits)
    figures["visitation"] = grid_figure(
        graph,
        train_visits,
        world,
        title=f"{method}: visits while learning",
        reduce="sum",
        log_scale=True,
        label="visits",
    )
    figures["visitation_eval"] = grid_figure(
        graph,
        eval_visits,
        world,
        title=f"{method}: visits of the final policy",
        reduce="sum",
        log_scale=True,
        label="visits",
    )
    for name, fig in figures.items():
        save_figure(fig, run.path(f"{name}.png"))
        run.tb.add_figure(f"figures/{name}", fig, close=False)
        plt.close(fig)
    atomic_write_text(
        run.path("visitation.csv"),
        visitation_csv(graph, {"train_visits": train_visits, "eval_visits": eval_visits}),
    )
