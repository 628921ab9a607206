"""Alg. 3 of LaSH: reward-free discovery of a skill hierarchy, level by level.

Per level: explore ``explore_steps`` primitive steps with the current DAG, learn a Laplacian
representation from all states gathered so far, turn eigenvectors (both signs) into skills
over the current DAG (planned on the seen transitions, or learned by DQN), append them, and
write the DAG folder, the level's eigenvectors and the metrics. The run folder is complete and
loadable after every level."""

from __future__ import annotations

import csv
import io
import time
from typing import Any

import numpy as np
import torch

from lash_cli.buffers import TrajectoryBuffer
from lash_cli.envs.graph import StateGraph, enumerate_states
from lash_cli.envs.minigrid_env import make_env
from lash_cli.errors import RunError
from lash_cli.explore import Explorer, coverage, explore, make_explorer
from lash_cli.laplacian.exact import quality
from lash_cli.laplacian.trainer import train_laplacian
from lash_cli.runs import (
    CHECKPOINT,
    Run,
    atomic_write_text,
    open_checkpoint,
    resumable,
    write_checkpoint,
)
from lash_cli.schema import DiscoverConfig
from lash_cli.skills.dag import Level, Skill, SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.learner import (
    EigenPurpose,
    choose_eigenvectors,
    learn_skills,
    one_step_scales,
)
from lash_cli.skills.planner import EmpiricalModel
from lash_cli.skills.stats import skill_stats
from lash_cli.skills.storage import load_dag, save_dag


def eigenvectors_csv(graph: StateGraph, f: np.ndarray) -> str:
    """One row per reachable state: its fields, then ``f1..fd`` in eigenvalue order."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*graph.fields, *(f"f{i + 1}" for i in range(f.shape[1]))])
    for row, values in zip(graph.table(), f, strict=True):
        w.writerow([*row.tolist(), *(f"{v:.6g}" for v in values)])
    return buf.getvalue()


def _resume(
    cfg: DiscoverConfig,
    run: Run,
    config: dict[str, Any],
    dag: SkillDAG,
    trajectories: TrajectoryBuffer,
    walker: Walker,
    explorer: Explorer,
    rng: np.random.Generator,
    metrics: dict[str, Any],
) -> tuple[int, dict[str, Any], EmpiricalModel | None]:
    """Restore the last completed level from ``run/checkpoint.safetensors``; returns the level
    to start at, the metrics so far and the planner's run-wide model (None if it has none).
    Without a checkpoint the run starts at level 1."""
    found = open_checkpoint(run.root, config)
    if found is None:
        run.console.print(
            f"resume=true: no checkpoint in {run.root}, starting at level 1", soft_wrap=True
        )
        return 1, metrics, None
    arrays, meta = found
    level = int(meta["level"])
    walker.dag = load_dag(run.root / "dag").up_to(level)  # a level saved after it is redone
    trajectories.load_arrays(arrays)
    explorer.load_state(arrays)
    torch.set_rng_state(torch.from_numpy(arrays["torch_rng"]))
    rng.bit_generator.state = meta["rng"]
    walker.restore(meta["walker"])
    model = EmpiricalModel.from_arrays("model", arrays) if "model.states" in arrays else None
    run.console.print(f"resumed {run.root} after level {level} of {cfg.levels}", soft_wrap=True)
    return level + 1, dict(meta["metrics"]), model


def discover(cfg: DiscoverConfig, run: Run, config_dict: dict[str, Any]) -> SkillDAG:
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    env = make_env(cfg.env, reward_free=True, seed=cfg.seed)
    graph = enumerate_states(cfg.env)
    laplacian_matrix = graph.laplacian()
    obs_dim = int(env.observation_space.shape[0])  # type: ignore[index]
    explorer = make_explorer(cfg.explorer, obs_dim)
    dag = SkillDAG(env.spec_dict(), env.action_names, env.state_fields, obs_dim)
    trajectories = TrajectoryBuffer(cfg.trajectory_capacity, obs_dim)
    walker = Walker(env, dag, max_node_steps=cfg.max_node_steps, trajectories=trajectories)
    metrics: dict[str, Any] = {
        "schema_version": 1,
        "command": "discover",
        "method": "lash",
        "status": "running",
        "env": env.spec_dict(),
        "n_states": graph.n_states,
        "seed": cfg.seed,
        "levels": [],
    }
    start = 1
    model: EmpiricalModel | None = None
    if cfg.resume:
        start, metrics, model = _resume(
            cfg, run, config_dict, dag, trajectories, walker, explorer, rng, metrics
        )
        dag = walker.dag
        metrics["status"] = "running"
    run.write_metrics(metrics)  # a run killed in level 1 still says what it was
    lcfg = cfg.laplacian
    stage = "start"
    try:
        for level in range(start, cfg.levels + 1):
            t0 = time.time()
            n_nodes = dag.n_nodes
            walker.visits.clear()
            first_episode = len(walker.episode_maxima)
            stage = f"level {level} explore"
            # The planned learner's model holds every decision of the level, exploration's too,
            # and with skills.memory=run those of the levels before (frozen nodes, deterministic
            # world: an outcome seen once stays true).
            if model is None or cfg.skills.memory == "level":
                model = EmpiricalModel(obs_dim) if cfg.skills.learner == "planned" else None
            walker.on_decision = model.record if model is not None else None
            with run.phase(f"level {level}/{cfg.levels} explore", cfg.explore_steps) as advance:
                explore(walker, explorer, cfg.explore_steps, rng, advance)
            walker.on_decision = None
            visits = coverage(walker, since_episode=first_episode)
            t_explore = time.time()

            def log_laplacian(tag: str, value: float, step: int, level: int = level) -> None:
                run.log(tag, value, (level - 1) * lcfg.steps + step)  # one axis across levels

            stage = f"level {level} laplacian"
            with run.phase(f"level {level}/{cfg.levels} laplacian", lcfg.steps) as advance:
                encoder, lap_stats = train_laplacian(
                    lcfg,
                    trajectories,
                    seed=cfg.seed * 1000 + level,
                    log=log_laplacian,
                    progress=advance,
                )
            lap_quality = quality(encoder, graph.obs, laplacian_matrix)
            for tag, value in lap_quality.items():
                run.log(f"laplacian/{tag}", value, level)
            run.log("laplacian/overlap", lap_quality.get("overlap_4", np.nan), level)
            t_laplacian = time.time()

            sample = trajectories.sample_states(4096, rng)
            with torch.no_grad():
                f_sample = encoder(torch.as_tensor(sample)).numpy()
            used = sorted({(s.level, s.eigenvector) for s in dag.skills})
            f_old = [dag.eigenvectors(lv, sample)[:, e - 1] for lv, e in used]
            eigs, signs, skipped = choose_eigenvectors(
                cfg.skills_per_level, f_sample, f_old, cfg.max_correlation
            )
            scales = one_step_scales(encoder, trajectories, rng)[np.asarray(eigs) - 1]
            purpose = EigenPurpose(encoder, eigs, signs, scales.tolist())
            stage = f"level {level} skills"
            with run.phase(f"level {level}/{cfg.levels} skills", cfg.skills.steps) as advance:
                agents, plans = learn_skills(
                    walker,
                    purpose,
                    cfg.skills_per_level,
                    explorer,
                    cfg.skills,
                    cfg.agent,
                    rng,
                    seed=cfg.seed * 1000 + level,
                    log=run.log,
                    progress=advance,
                    model=model,
                )
            t_skills = time.time()

            multihead = len(agents) == 1
            skills = [
                Skill(
                    node=n_nodes + i,
                    level=level,
                    eigenvector=eigs[i],
                    sign=signs[i],
                    n_actions=n_nodes,
                    option_length=cfg.skills.option_length,
                    network=0 if multihead else i,
                    head=i if multihead else 0,
                    reward_scale=float(scales[i]),
                )
                for i in range(cfg.skills_per_level)
            ]
            for agent in agents:
                agent.q.eval()
            encoder_arch = {"obs_dim": obs_dim, "d": lcfg.d, "hidden": list(lcfg.hidden)}
            dag.add_level(
                Level(
                    level=level,
                    encoder=encoder,
                    encoder_arch=encoder_arch,
                    networks=[a.q for a in agents],
                    skills=[s.node for s in skills],
                    laplacian={"objective": lcfg.objective, "quality": lap_quality},
                    plans=plans,
                ),
                skills,
            )
            stage = f"level {level} skill stats"
            starts = list(walker.visits)
            picks = rng.choice(len(starts), size=min(cfg.eval_starts, len(starts)), replace=False)
            stats = skill_stats(
                make_env(cfg.env, reward_free=True, seed=cfg.seed + 1),
                dag,
                [starts[i] for i in picks],
                cfg.max_node_steps,
                rng,
                skills=skills,
            )
            for s in skills:
                s.stats = stats[s.node]
                run.log(f"skills/{dag.node_name(s.node)}/mean_gain", s.stats["mean_gain"], level)

            atomic_write_text(
                run.path(f"level_{level}", "eigenvectors.csv"),
                eigenvectors_csv(graph, encoder(torch.as_tensor(graph.obs)).detach().numpy()),
            )
            dag.env_steps = walker.env_steps
            save_dag(dag, run.path("dag"), config_dict)
            t_end = time.time()
            metrics["levels"].append(
                {
                    "level": level,
                    "exploration": visits,
                    "laplacian": {**lap_stats, **lap_quality},
                    "eigenvectors": eigs,
                    "signs": signs,
                    "skipped_correlated": skipped,
                    "skills": [
                        {"node": s.node, "name": dag.node_name(s.node), **s.stats} for s in skills
                    ],
                    "seconds": {
                        "explore": t_explore - t0,
                        "laplacian": t_laplacian - t_explore,
                        "skills": t_skills - t_laplacian,
                        "total": t_end - t0,
                    },
                }
            )
            metrics["env_steps"] = walker.env_steps
            metrics["wall_seconds"] = time.time() - run.started
            run.write_metrics(metrics)
            sps = walker.env_steps / max(1e-9, time.time() - run.started)
            run.log("charts/SPS", sps, walker.env_steps)
            kept = model if cfg.skills.memory == "run" else None  # the next level's model
            write_checkpoint(
                run.root / CHECKPOINT,
                {
                    **trajectories.arrays(),
                    **explorer.state(),
                    **(kept.arrays("model") if kept is not None else {}),
                    "torch_rng": torch.get_rng_state().numpy(),
                },
                {
                    "level": level,
                    "config": resumable(config_dict),
                    "rng": rng.bit_generator.state,
                    "walker": walker.snapshot(),
                    "metrics": metrics,
                },
            )
    except RunError as e:  # the DAG of the last complete level stays on disk, valid
        metrics["status"] = "failed"
        metrics["error"] = f"{stage}: {e}"
        run.write_metrics(metrics)
        raise type(e)(metrics["error"]) from None
    except KeyboardInterrupt:  # the DAG of the last complete level stays on disk, valid
        metrics.update({"status": "interrupted", "error": f"interrupted in {stage}"})
        run.write_metrics(metrics)
        raise
    metrics["status"] = "complete"
    metrics["pretrain_env_steps"] = walker.env_steps
    run.write_metrics(metrics)
    return dag
