"""Alg. 3 of LaSH: reward-free discovery of a skill hierarchy, level by level.

Per level: explore ``explore_steps`` primitive steps with the current DAG, fit a Laplacian
representation to all states gathered so far, choose eigenvectors (both signs) as the
level's eigen-purposes, learn those skills over the current DAG, and record the level: the DAG
folder, its eigenvectors, metrics and a checkpoint. The run folder is complete and loadable
after every level. :func:`discover` reads as the algorithm; :class:`Discovery` holds the run's
state and does each step."""

from __future__ import annotations

import csv
import io
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from lash_cli.agents.learner import LinearSchedule, make_replay
from lash_cli.buffers import TrajectoryBuffer
from lash_cli.config.discover import DiscoverConfig
from lash_cli.core.decisions import chain
from lash_cli.core.networks import Encoder
from lash_cli.core.state import RandomState, Stateful
from lash_cli.envs import StateGraph, enumerate_states, make_env, visited_states
from lash_cli.laplacian.exact import quality
from lash_cli.laplacian.trainer import build_encoder, train_laplacian, untrained_encoder
from lash_cli.runs import Run, RunLoop, atomic_write_text
from lash_cli.skills.dag import Level, Skill, SkillDAG
from lash_cli.skills.execute import Walker
from lash_cli.skills.explore import coverage, explore, explorer_hook, make_explorer
from lash_cli.skills.learner import (
    DQNSkills,
    Experience,
    LevelSkills,
    SkillLearner,
    learn_skills,
)
from lash_cli.skills.model import OutcomeModel
from lash_cli.skills.planner import PlannedSkills
from lash_cli.skills.purpose import (
    EigenPurpose,
    choose_eigenvectors,
    one_step_scales,
    reward_unit,
)
from lash_cli.skills.stats import skill_stats
from lash_cli.skills.storage import load_dag, save_dag

POSITION = (0, 1)
"""The agent's x, y in every compact observation (``skills.purpose=position``)."""


def discover(cfg: DiscoverConfig, run: Run, config: dict[str, Any]) -> SkillDAG:
    """Alg. 3, with a checkpoint after every level (``resume=true`` continues after it)."""
    d = Discovery(cfg, run)
    loop = RunLoop(run, config, d.metrics)
    start = d.resume(loop) if cfg.resume else 1
    loop.write(status="running")  # a run killed in level 1 still says what it was
    with loop.guard():
        for level in range(start, cfg.levels + 1):
            clock = [time.time()]
            loop.stage = f"level {level} explore"
            explored = d.explore(level)
            clock.append(time.time())
            loop.stage = f"level {level} laplacian"
            encoder, laplacian = d.fit_laplacian(level)
            clock.append(time.time())
            purposes = d.choose_purposes(encoder, level)
            loop.stage = f"level {level} skills"
            learned = d.learn_skills(level, purposes.purpose)
            clock.append(time.time())
            loop.stage = f"level {level} skill stats"
            skills = d.add_level(level, encoder, purposes, learned, laplacian)
            d.record(level, loop, explored, laplacian, purposes, skills, clock)
    loop.write(status="complete", pretrain_env_steps=d.walker.env_steps)
    return d.dag


@dataclass
class Purposes:
    """A level's eigen-purposes: which eigenvectors, their signs and one-step scales."""

    purpose: EigenPurpose
    eigenvectors: list[int]
    signs: list[int]
    scales: np.ndarray
    skipped: list[int]  # correlated with an eigenvector the DAG already uses


class Discovery:
    """One discover run's state across levels: the env and its exact graph (None where the
    world has more than quality.max_states states), the DAG, the
    states seen (for the Laplacian), the outcome model (for the planner and explorer) and the
    walker that runs nodes."""

    def __init__(self, cfg: DiscoverConfig, run: Run) -> None:
        self.cfg, self.run = cfg, run
        torch.manual_seed(cfg.seed)
        self.rng = np.random.default_rng(cfg.seed)
        env = make_env(cfg.env, reward_free=True, seed=cfg.seed, max_states=cfg.quality.max_states)
        # ground truth where the world is small enough to enumerate
        self.graph = enumerate_states(cfg.env, cfg.quality.max_states)
        self.laplacian_matrix = None if self.graph is None else self.graph.sparse_laplacian()
        if self.graph is None:
            why = (
                f"draws a new layout every episode (seeds {list(cfg.env.layout_range or ())})"
                if cfg.env.per_episode
                else f"has more than quality.max_states={cfg.quality.max_states} reachable states"
            )
            run.console.print(
                f"{cfg.env.id or cfg.env.name} {why}: running without exact ground truth",
                soft_wrap=True,
            )
        self.model = OutcomeModel(env.obs_spec)  # every decision of every phase lands here
        self.explorer = make_explorer(cfg.explorer, self.model, cfg.seed)
        self.dag = SkillDAG(env.spec_dict(), env.action_names, env.state_fields, env.obs_spec)
        self.trajectories = TrajectoryBuffer(cfg.trajectory_capacity, env.obs_spec)
        self.experience = None  # the DQN skill learners' replay of every decision
        if cfg.skills.learner != "planned":
            flat = cfg.skills.hierarchy == "flat"
            self.experience = Experience(
                make_replay(cfg.agent, env.obs_spec),
                cfg.skills.memory,
                len(env.action_names) if flat else None,
            )
        self.walker = Walker(
            env,
            self.dag,
            max_node_steps=cfg.max_node_steps,
            trajectories=self.trajectories,
            on_decision=chain(
                self.model.record,
                explorer_hook(self.explorer),
                None if self.experience is None else self.experience.record,
            ),
        )
        self.metrics: dict[str, Any] = {
            "schema_version": 1,
            "command": "discover",
            "method": "lash",
            "status": "running",
            "env": env.spec_dict(),
            "ground_truth": self.graph is not None,
            "n_states": None if self.graph is None else self.graph.n_states,
            "seed": cfg.seed,
            "levels": [],
        }

    def parts(self) -> dict[str, Stateful]:
        parts: dict[str, Stateful] = {
            "trajectories": self.trajectories,
            "model": self.model,
            "walker": self.walker,
            "random": RandomState(self.rng),
        }
        if self.experience is not None:
            parts["experience"] = self.experience
        return parts

    def resume(self, loop: RunLoop) -> int:
        """Continue after the checkpoint's level (a level saved after it is redone); returns
        the level to start at."""
        state = loop.resume(self.parts())
        if state is None:
            loop.run.console.print(
                f"resume=true: no checkpoint in {loop.run.root}, starting at level 1",
                soft_wrap=True,
            )
            return 1
        self.metrics = loop.metrics
        level = int(state["level"])
        self.dag = self.walker.dag = load_dag(loop.run.root / "dag").up_to(level)
        loop.run.console.print(
            f"resumed {loop.run.root} after level {level} of {self.cfg.levels}", soft_wrap=True
        )
        return level + 1

    def explore(self, level: int) -> dict[str, int]:
        """Alg. 3: gather ``explore_steps`` of experience with the current DAG; returns what it
        covered."""
        walker = self.walker
        walker.visits.clear()
        first_episode = len(walker.episode_maxima)
        self.model.level, self.model.exploring = level, True
        if self.experience is not None:
            self.experience.begin("explore")
        title = f"level {level}/{self.cfg.levels} explore"
        with self.run.phase(title, self.cfg.explore_steps) as advance:
            explore(walker, self.explorer, self.cfg.explore_steps, self.rng, advance)
        self.model.exploring = False  # what follows is skill learning
        return coverage(walker, since_episode=first_episode)

    def fit_laplacian(self, level: int) -> tuple[Encoder, dict[str, dict[str, float]]]:
        """Alg. 3: the Laplacian representation of every state gathered so far, scored
        against the exact eigenvectors of the enumerated graph. The ablations of
        ``skills.purpose`` replace it by the untrained encoder (``random``) or learn it from
        the agent's position alone (``position``)."""
        cfg, lcfg = self.cfg, self.cfg.laplacian
        seed, torso = cfg.seed * 1000 + level, cfg.agent.torso

        def log(tag: str, value: float, step: int) -> None:
            self.run.log(tag, value, (level - 1) * lcfg.steps + step)  # one axis for all levels

        if cfg.skills.purpose == "random":
            encoder = untrained_encoder(lcfg, self.trajectories, seed, torso)
            stats: dict[str, float] = {"steps": 0.0}
        else:
            keep = POSITION if cfg.skills.purpose == "position" else None
            with self.run.phase(f"level {level}/{cfg.levels} laplacian", lcfg.steps) as advance:
                encoder, stats = train_laplacian(
                    lcfg,
                    self.trajectories,
                    seed=seed,
                    torso=torso,
                    encoder=build_encoder(lcfg, self.trajectories.spec, seed, torso, keep),
                    log=log,
                    progress=advance,
                )
        if self.graph is None:
            return encoder, {"training": stats, "quality": {}}
        scores = quality(encoder, self.graph.obs, self.laplacian_matrix)
        for tag, value in scores.items():
            self.run.log(f"laplacian/{tag}", value, level)
        self.run.log("laplacian/overlap", scores.get("overlap_4", np.nan), level)
        return encoder, {"training": stats, "quality": scores}

    def choose_purposes(self, encoder: Encoder, level: int) -> Purposes:
        """Alg. 3: eigenvectors 2, 3, ... with both signs, skipping those too correlated with
        one a DAG skill already follows, each scaled so a good primitive step earns ~1, or
        (:func:`~lash_cli.skills.purpose.reward_unit`) a good decision of the level's longest
        nodes."""
        cfg = self.cfg
        sample = self.trajectories.sample_states(4096, self.rng)
        f_sample = encoder.embed(sample)
        used = sorted({(s.level, s.eigenvector) for s in self.dag.skills})
        f_old = [self.dag.eigenvectors(lv, sample)[:, e - 1] for lv, e in used]
        eigs, signs, skipped = choose_eigenvectors(
            cfg.skills_per_level, f_sample, f_old, cfg.max_correlation
        )
        scales = one_step_scales(encoder, self.trajectories, self.rng)[np.asarray(eigs) - 1]
        scales = scales * reward_unit(cfg.skills, cfg.option_length, level)
        purpose = EigenPurpose(encoder, eigs, signs, scales.tolist())
        return Purposes(purpose, eigs, signs, scales, skipped)

    def learn_skills(self, level: int, purpose: EigenPurpose) -> LevelSkills:
        """Alg. 3: the level's skills over the current DAG (over the primitives alone with
        ``skills.hierarchy=flat``), by the configured learner."""
        cfg, s = self.cfg, self.cfg.skills
        n_actions = self.n_actions()
        seed = cfg.seed * 1000 + level
        epsilon = LinearSchedule(s.epsilon_start, s.epsilon_end, s.epsilon_fraction * s.steps)
        learner: SkillLearner
        if s.learner == "planned":
            learner = PlannedSkills(
                self.walker,
                self.model,
                purpose,
                cfg.skills_per_level,
                n_actions,
                s.network,
                cfg.agent,
                s.steps,
                s.replans,
                s.fit_steps,
                level if s.memory == "level" else None,
                seed,
                self.rng,
                self.run.log,
            )
        else:
            assert self.experience is not None  # kept for every learner but planned
            learner = DQNSkills(
                self.walker,
                purpose,
                cfg.skills_per_level,
                n_actions,
                s.network,
                cfg.agent,
                epsilon,
                s.steps,
                seed,
                self.rng,
                self.experience.replay,
                self.run.log,
                horizon=cfg.option_length if s.learner == "timed" else 0,
            )
        if self.experience is not None:
            self.experience.begin("skills")
        with self.run.phase(f"level {level}/{cfg.levels} skills", s.steps) as advance:
            return learn_skills(
                learner,
                self.walker,
                self.explorer,
                cfg.skills_per_level,
                n_actions,
                cfg.option_length,
                epsilon,
                s.steps,
                s.explore_mix,
                self.rng,
                advance,
            )

    def n_actions(self) -> int:
        """The nodes a new level's skills choose among: the whole DAG, or the primitives."""
        return self.dag.n_primitives if self.cfg.skills.hierarchy == "flat" else self.dag.n_nodes

    def add_level(
        self,
        level: int,
        encoder: Encoder,
        chosen: Purposes,
        learned: LevelSkills,
        laplacian: dict[str, dict[str, float]],
    ) -> list[Skill]:
        """Append the level's skills to the DAG, each with its stats against exact ground
        truth from sampled visited states."""
        cfg, n_nodes, n_actions = self.cfg, self.dag.n_nodes, self.n_actions()
        multihead = len(learned.networks) == 1
        timed = cfg.skills.learner == "timed"
        per_skill = cfg.option_length if timed else 1
        skills = [
            Skill(
                node=n_nodes + i,
                level=level,
                eigenvector=chosen.eigenvectors[i],
                sign=chosen.signs[i],
                n_actions=n_actions,
                option_length=cfg.option_length,
                network=0 if multihead else i,
                head=i * per_skill if multihead else 0,
                reward_scale=float(chosen.scales[i]),
                timed=timed,
                reward_unit=reward_unit(cfg.skills, cfg.option_length, level),
            )
            for i in range(cfg.skills_per_level)
        ]
        for net in learned.networks:
            net.eval()
        self.dag.add_level(
            Level(
                level=level,
                encoder=encoder,
                networks=learned.networks,
                skills=[s.node for s in skills],
                laplacian={"objective": cfg.laplacian.objective, "quality": laplacian["quality"]},
                plans=learned.plans,
            ),
            skills,
        )
        starts = list(self.walker.visits)
        picks = self.rng.choice(len(starts), size=min(cfg.eval_starts, len(starts)), replace=False)
        stats = skill_stats(
            make_env(
                cfg.env, reward_free=True, seed=cfg.seed + 1, max_states=cfg.quality.max_states
            ),
            self.dag,
            [starts[i] for i in picks],
            cfg.max_node_steps,
            self.rng,
            skills=skills,
        )
        for s in skills:
            s.stats = stats[s.node]
            self.run.log(
                f"skills/{self.dag.node_name(s.node)}/mean_gain", s.stats["mean_gain"], level
            )
        return skills

    def record(
        self,
        level: int,
        loop: RunLoop,
        explored: dict[str, int],
        laplacian: dict[str, dict[str, float]],
        chosen: Purposes,
        skills: list[Skill],
        clock: list[float],
    ) -> None:
        """Write the level: eigenvectors, the DAG, metrics and a checkpoint to resume from."""
        run, walker, encoder = self.run, self.walker, self.dag.levels[-1].encoder
        states = self.graph or visited_states(walker.env, walker.visits)
        atomic_write_text(
            run.path(f"level_{level}", "eigenvectors.csv"),
            eigenvectors_csv(states, encoder.embed(states.obs)),
        )
        self.dag.env_steps = walker.env_steps
        save_dag(self.dag, run.path("dag"), dict(loop.config))
        t0, t_explore, t_laplacian, t_skills = clock
        now = time.time()
        loop.metrics["levels"].append(
            {
                "level": level,
                "exploration": explored,
                "laplacian": {**laplacian["training"], **laplacian["quality"]},
                "eigenvectors": chosen.eigenvectors,
                "signs": chosen.signs,
                "skipped_correlated": chosen.skipped,
                "skills": [
                    {"node": s.node, "name": self.dag.node_name(s.node), **s.stats} for s in skills
                ],
                "seconds": {
                    "explore": t_explore - t0,
                    "laplacian": t_laplacian - t_explore,
                    "skills": t_skills - t_laplacian,
                    "total": now - t0,
                },
            }
        )
        loop.write(env_steps=walker.env_steps, wall_seconds=now - run.started)
        run.log("charts/SPS", walker.env_steps / max(1e-9, now - run.started), walker.env_steps)
        loop.checkpoint(self.parts(), level=level)


def eigenvectors_csv(graph: StateGraph, f: np.ndarray) -> str:
    """One row per reachable state (per visited state without ground truth): its fields, then
    ``f1..fd`` in eigenvalue order."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*graph.fields, *(f"f{i + 1}" for i in range(f.shape[1]))])
    for row, values in zip(graph.table(), f, strict=True):
        w.writerow([*row.tolist(), *(f"{v:.6g}" for v in values)])
    return buf.getvalue()
