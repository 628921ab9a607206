"""The typed schema of every config group, validated before any heavy import.

Each dataclass mirrors a group under conf/ and checks types (from its annotations, via
:func:`~lash_cli.errors.typed`) and ranges, naming the key in a one-line :class:`ConfigError`.
This module imports neither torch nor MiniGrid, so a command refuses bad input in well under a
second; what needs files (a DAG, a checkpoint) is checked next, still before any work."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from lash_cli.buffers import REPLAYS, ReplayBuffer, make_replay
from lash_cli.envs.config import EnvConfig
from lash_cli.errors import ConfigError, reject_unknown_keys, typed
from lash_cli.laplacian.config import LaplacianConfig

EXPLORERS = ("frontier", "greedy", "novelty", "random")
BASELINES = ("dqn", "rnd", "dceo", "random")
ACTION_SETS = ("augmented", "options", "primitives")
MODES = ("dqn", "random_walk")


def explorer_settings(m: Mapping[str, Any]) -> dict[str, Any]:
    """The ``explorer`` group: ``name`` (frontier | greedy | novelty | random)."""
    cfg = dict(m)
    name = cfg.get("name")
    if name not in EXPLORERS:
        raise ConfigError(f"explorer.name={name!r} is unknown: allowed {', '.join(EXPLORERS)}")
    if name == "greedy":
        cfg["epsilon"] = float(cfg.get("epsilon", 0.1))
        if not 0 <= cfg["epsilon"] <= 1:
            raise ConfigError(f"explorer.epsilon={cfg['epsilon']} is invalid: must be in [0, 1]")
    return cfg


@dataclass
class DQNConfig:
    hidden: tuple[int, ...] = (256, 256)  # MLP widths of the Q network
    lr: float = 5e-4  # Adam learning rate
    gamma: float = 0.99  # discount per primitive step
    batch_size: int = 128  # minibatch size per gradient step
    buffer_size: int = 100_000  # replay capacity in decisions
    learning_starts: int = 1_000  # decisions stored before the first update
    train_freq: int = 4  # decisions between gradient steps
    target_update: int = 500  # gradient steps between hard target-network copies
    double: bool = True  # double DQN: online net picks, target net evaluates
    max_grad_norm: float = 10.0  # gradient clipping
    replay: str = "prioritized"  # prioritized (Schaul et al., as the paper) | uniform
    per_alpha: float = 0.6  # prioritized replay: P(i) ∝ (|δ_i| + ε)^α
    per_beta: float = 0.4  # importance-weight exponent, annealed linearly to 1 over the run

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any], prefix: str = "agent") -> DQNConfig:
        reject_unknown_keys(m, (f.name for f in fields(cls)), prefix)
        cfg = cls(**typed(cls, m, prefix))
        checks = {
            "lr": cfg.lr > 0,
            "gamma": 0 < cfg.gamma <= 1,
            "batch_size": cfg.batch_size >= 1,
            "buffer_size": cfg.buffer_size >= cfg.batch_size,
            "learning_starts": cfg.learning_starts >= 0,
            "train_freq": cfg.train_freq >= 1,
            "target_update": cfg.target_update >= 1,
            "hidden": len(cfg.hidden) >= 1 and all(h >= 1 for h in cfg.hidden),
            "replay": cfg.replay in REPLAYS,
            "per_alpha": 0 <= cfg.per_alpha <= 1,
            "per_beta": 0 <= cfg.per_beta <= 1,
        }
        allowed = {
            "lr": "> 0",
            "gamma": "in (0, 1]",
            "batch_size": ">= 1",
            "buffer_size": f">= batch_size ({cfg.batch_size})",
            "learning_starts": ">= 0",
            "train_freq": ">= 1",
            "target_update": ">= 1",
            "hidden": "a non-empty list of positive widths",
            "replay": f"one of {', '.join(REPLAYS)}",
            "per_alpha": "in [0, 1]",
            "per_beta": "in [0, 1]",
        }
        for key, ok in checks.items():
            if not ok:
                raise ConfigError(
                    f"{prefix}.{key}={getattr(cfg, key)!r} is invalid: must be {allowed[key]}"
                )
        return cfg

    def make_replay(self, obs_dim: int, n_heads: int = 1) -> ReplayBuffer:
        return make_replay(
            self.replay,
            self.buffer_size,
            obs_dim,
            n_heads,
            {"alpha": self.per_alpha, "beta": self.per_beta},
        )


@dataclass
class TrainConfig:
    """The task phase's schedule and evaluation, shared by solve and every baseline."""

    epsilon_start: float = 1.0  # ε-greedy over the action set, linear from ...
    epsilon_end: float = 0.05  # ... to ...
    exploration_fraction: float = 0.5  # ... over this share of the budget (CleanRL's default)
    eval_episodes: int = 20  # episodes of the final policy
    eval_epsilon: float = 0.05  # ε of the final policy's evaluation (CleanRL's evaluate)
    max_node_steps: int = 1_000  # cap on the primitive steps of one node execution
    log_every: int = 100  # gradient steps between loss scalars

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any], prefix: str = "train") -> TrainConfig:
        reject_unknown_keys(m, (f.name for f in fields(cls)), prefix)
        cfg = cls(**typed(cls, m, prefix))
        for key in ("epsilon_start", "epsilon_end", "exploration_fraction", "eval_epsilon"):
            if not 0 <= getattr(cfg, key) <= 1:
                raise ConfigError(
                    f"{prefix}.{key}={getattr(cfg, key)} is invalid: must be in [0, 1]"
                )
        for key, low in (("eval_episodes", 0), ("max_node_steps", 1), ("log_every", 1)):
            if getattr(cfg, key) < low:
                raise ConfigError(
                    f"{prefix}.{key}={getattr(cfg, key)} is invalid: must be >= {low}"
                )
        return cfg

    def epsilon(self, step: int, budget: int) -> float:
        frac = min(1.0, step / max(1.0, self.exploration_fraction * budget))
        return self.epsilon_start + frac * (self.epsilon_end - self.epsilon_start)


@dataclass
class RNDConfig:
    hidden: tuple[int, ...] = (256, 256)  # MLP widths of target and predictor
    out_dim: int = 64  # embedding size
    lr: float = 1e-4  # predictor Adam learning rate (CleanRL's)
    int_coef: float = 1.0  # weight of the normalised bonus against the extrinsic reward
    int_gamma: float = 0.99  # discount of the intrinsic return whose std normalises the bonus
    obs_clip: float = 5.0  # normalised observations are clipped to ±obs_clip

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any], prefix: str = "baseline") -> RNDConfig:
        values = {k: v for k, v in m.items() if k != "name"}
        reject_unknown_keys(values, (f.name for f in fields(cls)), prefix)
        cfg = cls(**typed(cls, values, prefix))
        for key, ok, rule in (
            ("out_dim", cfg.out_dim >= 1, ">= 1"),
            ("lr", cfg.lr > 0, "> 0"),
            ("int_coef", cfg.int_coef >= 0, ">= 0"),
            ("int_gamma", 0 <= cfg.int_gamma < 1, "in [0, 1)"),
            ("obs_clip", cfg.obs_clip > 0, "> 0"),
        ):
            if not ok:
                raise ConfigError(f"{prefix}.{key}={getattr(cfg, key)} is invalid: must be {rule}")
        return cfg


@dataclass
class DCEOConfig:
    option_prob: float = 0.9  # P(start an option | exploring)
    termination: float = 0.1  # per-step option termination probability (mean duration 10)
    option_gamma: float = 0.99  # discount of the option learners
    option_epsilon: float = 0.01  # ε of an executing option's greedy policy (DCEO's)
    laplacian_every: int = 2  # DQN updates per Laplacian gradient step
    trajectory_capacity: int = 200_000  # states kept for the representation
    laplacian: LaplacianConfig | None = None

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any], prefix: str = "baseline") -> DCEOConfig:
        values = {k: v for k, v in m.items() if k != "name"}
        reject_unknown_keys(values, (f.name for f in fields(cls)), prefix)
        lap = LaplacianConfig.from_mapping(values.pop("laplacian", {}))
        cfg = cls(**typed(cls, values, prefix), laplacian=lap)
        for key, ok, rule in (
            ("option_prob", 0 <= cfg.option_prob <= 1, "in [0, 1]"),
            ("termination", 0 < cfg.termination <= 1, "in (0, 1]"),
            ("option_gamma", 0 < cfg.option_gamma <= 1, "in (0, 1]"),
            ("option_epsilon", 0 <= cfg.option_epsilon <= 1, "in [0, 1]"),
            ("laplacian_every", cfg.laplacian_every >= 1, ">= 1"),
            ("trajectory_capacity", cfg.trajectory_capacity >= 2, ">= 2"),
        ):
            if not ok:
                raise ConfigError(f"{prefix}.{key}={getattr(cfg, key)} is invalid: must be {rule}")
        return cfg


@dataclass
class SkillLearningConfig:
    steps: int = 25_000  # S: primitive env steps of behaviour per level
    option_length: int = 5  # L: decisions per skill execution
    network: str = "multihead"  # multihead: one network per level | separate: one DQN per skill
    explore_mix: float = 0.1  # ε of Alg. 3: share of decisions taken by the explorer
    epsilon_start: float = 1.0  # ε-greedy of the followed skill, annealed linearly ...
    epsilon_end: float = 0.05  # ... to this value ...
    epsilon_fraction: float = 0.5  # ... over this share of the steps
    learner: str = "planned"  # planned: skills.planner | dqn: DQN on the eigen-purpose (paper)
    replans: int = 5  # planned: value iterations during the phase; behaviour follows the plan
    fit_steps: int = 2_000  # planned: gradient steps fitting the Q network to the plan
    memory: str = "run"  # planned: the model holds what the whole run saw | level: this level's


SKILL_LEARNERS = ("dqn", "planned")
SKILL_MEMORIES = ("level", "run")


@dataclass
class DiscoverConfig:
    env: EnvConfig
    laplacian: LaplacianConfig
    agent: DQNConfig
    skills: SkillLearningConfig
    explorer: dict[str, Any]
    seed: int = 0
    levels: int = 3
    skills_per_level: int = 4
    explore_steps: int = 30_000  # E: primitive steps of exploration per level
    max_node_steps: int = 1_000  # cap on primitive steps of one node execution
    max_correlation: float = 0.9  # skip eigenvectors this correlated with a DAG skill's
    trajectory_capacity: int = 500_000  # states kept for the Laplacian (all levels' data)
    eval_starts: int = 32  # start states per skill for its stats
    resume: bool = False  # continue the run folder's checkpoint from its last completed level

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any]) -> DiscoverConfig:
        """Validate every user-facing key before any work starts."""
        m = {**m, **typed(cls, m, "")}
        if not isinstance(m["option_length"], int) or isinstance(m["option_length"], bool):
            raise ConfigError(
                f"option_length={m['option_length']!r} is invalid: must be an integer >= 1"
            )
        if int(m["levels"]) < 1:
            raise ConfigError(f"levels={m['levels']} is invalid: must be an integer >= 1")
        skills_map = dict(m["skills"])
        if int(m["option_length"]) < 1:
            raise ConfigError(
                f"option_length={m['option_length']} is invalid: must be an integer >= 1"
            )
        skill_keys = {f.name for f in fields(SkillLearningConfig)} - {"option_length"}
        reject_unknown_keys(skills_map, skill_keys, "skills")
        skills_map["option_length"] = m["option_length"]
        skills = SkillLearningConfig(**typed(SkillLearningConfig, skills_map, "skills"))
        if skills.network not in ("multihead", "separate"):
            raise ConfigError(
                f"skills.network={skills.network!r} is unknown: allowed multihead, separate"
            )
        if skills.learner not in SKILL_LEARNERS:
            raise ConfigError(
                f"skills.learner={skills.learner!r} is unknown: allowed {', '.join(SKILL_LEARNERS)}"
            )
        if skills.memory not in SKILL_MEMORIES:
            raise ConfigError(
                f"skills.memory={skills.memory!r} is unknown: allowed {', '.join(SKILL_MEMORIES)}"
            )
        for key, low in (("replans", 1), ("fit_steps", 0)):
            if getattr(skills, key) < low:
                raise ConfigError(
                    f"skills.{key}={getattr(skills, key)} is invalid: must be >= {low}"
                )
        for key in ("explore_mix", "epsilon_start", "epsilon_end", "epsilon_fraction"):
            value = getattr(skills, key)
            if not 0 <= value <= 1:
                raise ConfigError(f"skills.{key}={value} is invalid: must be in [0, 1]")
        if skills.steps < 0:
            raise ConfigError(f"skills.steps={skills.steps} is invalid: must be >= 0")
        env = EnvConfig.from_mapping(m["env"])
        lap = LaplacianConfig.from_mapping(m["laplacian"])
        n = int(m["skills_per_level"])
        if not 1 <= n <= 2 * (lap.d - 1):
            raise ConfigError(
                f"skills_per_level={n} is invalid: must be in 1..{2 * (lap.d - 1)} "
                f"(2 signs × the d-1={lap.d - 1} non-constant eigenvectors of laplacian.d={lap.d})"
            )
        cfg = cls(
            env=env,
            laplacian=lap,
            agent=DQNConfig.from_mapping(m["agent"]),
            skills=skills,
            explorer=explorer_settings(m["explorer"]),
            seed=int(m["seed"]),
            levels=int(m["levels"]),
            skills_per_level=n,
            explore_steps=int(m["explore_steps"]),
            max_node_steps=int(m["max_node_steps"]),
            max_correlation=float(m["max_correlation"]),
            trajectory_capacity=int(m["trajectory_capacity"]),
            eval_starts=int(m["eval_starts"]),
            resume=bool(m.get("resume", False)),
        )
        for key in ("explore_steps", "eval_starts"):
            if getattr(cfg, key) < 0:
                raise ConfigError(f"{key}={getattr(cfg, key)} is invalid: must be >= 0")
        for key in ("max_node_steps", "trajectory_capacity"):
            if getattr(cfg, key) < 2:
                raise ConfigError(f"{key}={getattr(cfg, key)} is invalid: must be >= 2")
        return cfg


@dataclass
class TaskRunConfig:
    """A validated solve or baseline run."""

    command: str
    method: str  # lash | lash_random_walk | dqn | rnd | dceo | random
    env: EnvConfig
    agent: DQNConfig
    train: TrainConfig
    seed: int
    budget: int
    actions: str = "primitives"
    dag_spec: str | None = None  # solve's ``dag=``: latest, a folder, a run folder or a glob
    runs_root: Path = Path("outputs")  # where dag=latest looks
    dag: Path | None = None  # the DAG folder, once located (tasks.locate_dag)
    dag_levels: int | None = None  # use the skills of levels 1..dag_levels (None: all)
    rnd: RNDConfig | None = None
    dceo: DCEOConfig | None = None
    resume: bool = False  # continue the run folder's checkpoint

    @classmethod
    def from_mapping(cls, m: Mapping[str, Any]) -> TaskRunConfig:
        """Validate every value; the DAG itself is located and checked by ``tasks.locate_dag``."""
        command = str(m["command"])
        m = {**m, **typed(cls, {k: m[k] for k in ("seed", "budget", "resume") if k in m}, "")}
        budget = m["budget"]
        if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
            raise ConfigError(f"budget={budget!r} is invalid: must be an integer >= 1 (env steps)")
        env = EnvConfig.from_mapping(m["env"])
        common: dict[str, Any] = {
            "command": command,
            "env": env,
            "agent": DQNConfig.from_mapping(m["agent"]),
            "train": TrainConfig.from_mapping(m["train"]),
            "seed": int(m["seed"]),
            "budget": budget,
            "resume": bool(m.get("resume", False)),
        }
        if command == "baseline":
            b = m["baseline"]
            name = b.get("name")
            if name not in BASELINES:
                raise ConfigError(f"baseline={name!r} is unknown: allowed {', '.join(BASELINES)}")
            extra: dict[str, Any] = {}
            if name == "rnd":
                extra["rnd"] = RNDConfig.from_mapping(b)
            elif name == "dceo":
                extra["dceo"] = DCEOConfig.from_mapping(b)
            elif len(b) > 1:
                raise ConfigError(
                    f"baseline {name} takes no settings, got {sorted(set(b) - {'name'})}"
                )
            return cls(method=name, **common, **extra)
        s = m["solve"]
        actions, mode, levels = s["actions"], s["mode"], s["levels"]
        if actions not in ACTION_SETS:
            raise ConfigError(
                f"solve.actions={actions!r} is unknown: allowed {', '.join(ACTION_SETS)}"
            )
        if mode not in MODES:
            raise ConfigError(f"solve.mode={mode!r} is unknown: allowed {', '.join(MODES)}")
        if levels is not None and (
            isinstance(levels, bool) or not isinstance(levels, int) or levels < 1
        ):
            raise ConfigError(
                f"solve.levels={levels!r} is invalid: must be an integer >= 1 or null (all)"
            )
        method = "lash" if mode == "dqn" else "lash_random_walk"
        return cls(
            method=method,
            actions=actions,
            dag_spec=str(m["dag"]),
            runs_root=Path(str(m["runs_root"])),
            dag_levels=levels,
            **common,
        )
