"""Every shipped config composes and validates, and the README's defaults are the shipped ones."""

import itertools
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from omegaconf import OmegaConf

from lash_cli.config import config_dir
from lash_cli.config.discover import DiscoverConfig
from lash_cli.config.evaluate import EvaluateConfig
from lash_cli.config.task import TaskRunConfig
from lash_cli.core.errors import ConfigError

ROOT = config_dir()
README = Path(__file__).resolve().parents[1] / "README.md"
COMMANDS = ("discover", "solve", "baseline", "evaluate")


def options(group: str) -> list[str]:
    return sorted(p.stem for p in (ROOT / group).glob("*.yaml"))


def composed(command: str, overrides=(), hydra: bool = False):
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(ROOT), version_base="1.3"):
        return compose(command, overrides=list(overrides), return_hydra_config=hydra)


def parse(command: str, cfg) -> object:
    plain = OmegaConf.to_container(cfg, resolve=False)
    plain.pop("hydra", None)
    if command == "discover":
        return DiscoverConfig.parse(plain)
    if command == "evaluate":
        return EvaluateConfig.parse(plain)
    return TaskRunConfig.from_mapping(plain)


@pytest.mark.parametrize(
    "env, laplacian, explorer",
    list(itertools.product(options("env"), options("laplacian"), options("explorer"))),
)
def test_discover_config_composes_and_validates(env, laplacian, explorer):
    picked = [f"env={env}", f"laplacian={laplacian}", f"explorer={explorer}"]
    if env == "minigrid":
        picked.append("env.id=MiniGrid-Empty-5x5-v0")
    cfg = composed("discover", picked)
    dcfg = parse("discover", cfg)
    assert dcfg.env.name == env and dcfg.laplacian.objective == laplacian
    assert dcfg.explorer.name == explorer


def discover_only(preset: str) -> bool:
    """A preset that sets discover's skill learner or explorer (solve and baseline refuse it)."""
    text = (config_dir() / "experiment" / f"{preset}.yaml").read_text()
    return "# discover preset; tasks:" in text


@pytest.mark.parametrize("preset", [None, *options("experiment")])
@pytest.mark.parametrize("command", COMMANDS[:3])
def test_every_command_and_preset_validates(command, preset):
    if preset and command != "discover" and discover_only(preset):
        pytest.skip("a discover preset; test_cli checks the refusal")
    extra = [f"experiment={preset}"] if preset else []
    choices = options("baseline") if command == "baseline" else [None]
    for choice in choices:
        cfg = composed(command, [*extra, *([f"baseline={choice}"] if choice else [])])
        run = parse(command, cfg)
        if preset:
            assert run.env.name == cfg.env.name
            assert run.env.name in ("doorkey", "minigrid")
            if run.env.name == "minigrid":
                assert run.env.id.startswith("MiniGrid-")
                assert run.env.obs == ("egocentric" if "egocentric" in preset else "grid")
        if choice:
            assert run.method == choice


def test_evaluate_config_validates():
    assert parse("evaluate", composed("evaluate")).runs == ["outputs/multirun"]


def readme_tables() -> dict[str, list[list[str]]]:
    """README tables by their first header cell, cells stripped."""
    tables: dict[str, list[list[str]]] = {}
    rows: list[list[str]] = []
    for line in [*README.read_text().splitlines(), ""]:
        if line.startswith("|"):
            rows.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif rows:
            tables[rows[0][0]] = [r for r in rows[2:]]
            rows = []
    return tables


def literal(cell: str):
    """The backticked value of a README cell, as YAML reads it."""
    found = re.match(r"`([^`]*)`", cell)
    assert found, f"README cell {cell!r} has no `value`"
    return yaml.safe_load(found.group(1))


@pytest.mark.parametrize("command", COMMANDS[:3])
def test_readme_defaults_are_the_composed_ones(command):
    tables = readme_tables()
    title = f"`lash {command}` key"
    assert title in tables, f"README has no defaults table headed {title!r}"
    cfg = composed(command, hydra=True)
    choices = cfg.hydra.runtime.choices
    missing = object()
    for row in tables[title]:
        key, default = literal(row[0]), literal(row[1])
        if key in choices:
            actual = choices[key]
        else:
            actual = OmegaConf.select(cfg, key, default=missing)
            assert actual is not missing, f"README names {key}, which lash {command} lacks"
            actual = OmegaConf.to_container(actual) if OmegaConf.is_config(actual) else actual
        assert actual == default, f"README says {key}={default!r}, lash {command} has {actual!r}"


def test_readme_presets_are_the_shipped_ones():
    rows = readme_tables()["preset"]
    assert sorted(literal(r[0]) for r in rows) == options("experiment")
    for row in rows:
        preset = literal(row[0])
        cfg = composed("discover" if discover_only(preset) else "solve", [f"experiment={preset}"])
        keys = ("env.name", "env.id", "env.size", "env.layout_seed", "env.max_steps", "env.task")
        for cell, key in zip(row[1:9], (*keys, "env.obs", "budget"), strict=True):
            assert literal(cell) == OmegaConf.select(cfg, key), (row[0], key)


def test_launcher_configs_exist():
    assert {"joblib", "slurm", "ray_cluster"} <= set(options("hydra/launcher"))


def test_slurm_launcher_composes_with_the_plugin():
    cfg = composed("discover", ["hydra/launcher=slurm"], hydra=True)
    launcher = cfg.hydra.launcher
    assert launcher._target_.endswith("SlurmLauncher")
    assert launcher.cpus_per_task == 1 and launcher.timeout_min >= 10


def test_ray_launcher_composes_with_the_plugin():
    pytest.importorskip("hydra_plugins.hydra_ray_launcher")  # the ray extra; nox installs it
    cfg = composed("discover", ["hydra/launcher=ray_cluster"], hydra=True)
    launcher = cfg.hydra.launcher
    assert launcher._target_.endswith("RayLauncher")
    assert launcher.ray.init.address == "auto" and launcher.ray.remote.num_cpus == 1
    # the plugin's 75 MB default is refused by ray when joining a running cluster
    assert "object_store_memory" in launcher.ray.init
    assert launcher.ray.init.object_store_memory is None


@pytest.mark.parametrize(
    "baseline, env, expected",
    [
        ("dqn", ["env=doorkey", "env.size=5"], (0.0, 1.0)),
        ("dceo", ["env=doorkey", "env.size=5"], (0.0, 1.0)),
        ("dqn", ["env=minigrid", "env.id=MiniGrid-Empty-5x5-v0"], (-1.0, 1.0)),
    ],
)
def test_the_task_critic_takes_its_target_settings(baseline, env, expected):
    """agent.clip_targets: a predicate task pays 1 once; MiniGrid's own reward
    (env.task=reward) also -1. agent.operator=consistent reaches the critic."""
    from lash_cli.envs import make_env
    from lash_cli.skills.dag import SkillDAG
    from lash_cli.tasks import build_agent

    for clip in (False, True):
        operator = "consistent" if clip else "bellman"
        overrides = [f"baseline={baseline}", *env, f"agent.operator={operator}"]
        overrides.append(f"agent.clip_targets={str(clip).lower()}")
        run = parse("baseline", composed("baseline", overrides))
        world = make_env(run.env, reward_free=False, seed=0, max_states=100)
        dag = SkillDAG(world.spec_dict(), world.action_names, world.state_fields, world.obs_spec)
        agent = build_agent(
            run, world, dag, len(world.action_names), np.random.default_rng(0), None
        )
        critic = agent.learner.heads["main"].critic
        assert critic.value_range == (expected if clip else None)
        assert critic.consistent == clip


def test_clip_targets_refuses_rnd_whose_bonus_has_no_bound():
    cfg = composed("baseline", ["baseline=rnd", "agent.clip_targets=true"])
    with pytest.raises(ConfigError, match=r"agent.clip_targets=true .* baseline=rnd"):
        parse("baseline", cfg)


@pytest.mark.parametrize("setting", ["agent.operator=consistent", "agent.clip_targets=true"])
def test_discover_refuses_the_task_critics_target_settings(setting):
    with pytest.raises(ConfigError, match="task critic of lash solve and lash baseline"):
        parse("discover", composed("discover", [setting]))
