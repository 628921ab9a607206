"""Finding the DAG a task run names (``dag=``, ``equal_total=``) and checking, before any work
starts, that it was discovered on the same MDP as the env it is used on."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from lash_cli.config.env import EnvConfig
from lash_cli.config.task import TaskRunConfig
from lash_cli.core.errors import ConfigError
from lash_cli.envs import World, build_world
from lash_cli.skills.storage import MANIFEST, DAGError, read_manifest

LAYOUT_FIELDS = (
    "name",
    "id",
    "size",
    "layout_seed",
    "start",
    "goal",
    "key",
    "door",
    "obs",
    "actions",
    "interactions",
)
"""Env-spec fields that must agree between a DAG and the env it is used on."""
_BEFORE_OBS = {"obs": "compact", "actions": "directional"}
"""What a DAG manifest written before observations and action sets were options meant."""


def locate_dag(cfg: TaskRunConfig) -> TaskRunConfig:
    """Solve's DAG: find it (:func:`resolve_dag`), refuse one from another MDP and check that
    ``solve.levels`` and the action set fit it, all before any work starts. A baseline with
    ``equal_total`` gets that DAG's discovery env steps added to its budget."""
    if cfg.equal_total_spec is not None:
        return equal_total(cfg, cfg.equal_total_spec)
    if cfg.dag_spec is None:
        return cfg
    folder, manifest = fitting_dag(cfg, cfg.dag_spec)
    n_levels = len(manifest["levels"])
    levels = cfg.dag_levels or n_levels
    if levels > n_levels:
        raise ConfigError(
            f"solve.levels={levels} is invalid: the DAG {folder} has {n_levels} level(s)"
        )
    n_skills = sum(len(lv["skills"]) for lv in manifest["levels"][:levels])
    if cfg.actions == "options" and n_skills == 0:
        raise ConfigError(f"solve.actions=options needs skills, but the DAG {folder} has none")
    return cfg.replace(dag=folder, dag_levels=levels)


def fitting_dag(cfg: TaskRunConfig, spec: str, key: str = "dag") -> tuple[Path, Mapping[str, Any]]:
    """The DAG ``spec`` names and its manifest, refused when it was discovered on another MDP."""
    folder = resolve_dag(spec, cfg.env, cfg.runs_root, key)
    manifest = read_manifest(folder)
    check_dag_fits(
        manifest, build_world(cfg.env.replace(random_start=False), reward_free=False), folder
    )
    return folder, manifest


def equal_total(cfg: TaskRunConfig, spec: str | int) -> TaskRunConfig:
    """A baseline at the total env steps of LaSH on that DAG: its discovery steps plus the same
    task budget (the DAG must come from the baseline's MDP). A number is those discovery steps
    themselves, for a DAG that is no longer at hand (a LaSH run's ``pretrain_env_steps``)."""
    if isinstance(spec, int):
        if spec < 0:
            raise ConfigError(
                f"equal_total={spec} is invalid: must be a DAG folder or a number of "
                "discovery env steps >= 0"
            )
        return cfg.replace(discovery_steps=spec, budget=cfg.budget + spec)
    folder, manifest = fitting_dag(cfg, spec, "equal_total")
    steps = manifest.get("env_steps")
    if not isinstance(steps, int) or isinstance(steps, bool):
        raise ConfigError(f"equal_total={spec}: the DAG {folder} records no discovery env steps")
    return cfg.replace(equal_total=folder, discovery_steps=steps, budget=cfg.budget + steps)


def resolve_dag(value: str, env: EnvConfig, runs_root: Path, key: str = "dag") -> Path:
    """``latest`` (newest discover run of this env and layout under ``runs_root``), a DAG
    folder, a run folder holding ``dag/``, or a glob matching exactly one of those."""
    if value == "latest":
        found = []
        for pattern in ("discover/*/*/dag", "multirun/discover/*/*/*/dag"):
            for folder in runs_root.glob(pattern):
                try:
                    spec = read_manifest(folder)["env"]
                except DAGError:
                    continue
                if all(spec.get(k) == v for k, v in _layout_of(env).items()):
                    found.append(folder)
        if not found:
            raise ConfigError(
                f"{key}=latest: no discover run for env {env.name} (size {env.size}, layout_seed "
                f"{env.layout_seed}) under {runs_root}/; run `lash discover` first "
                "or pass dag=<folder>"
            )
        return max(found, key=lambda f: (f / MANIFEST).stat().st_mtime)
    if any(c in value for c in "*?["):
        matches = (
            sorted(Path().glob(value))
            if not Path(value).is_absolute()
            else sorted(Path("/").glob(value.lstrip("/")))
        )
        if len(matches) != 1:
            raise ConfigError(
                f"{key}={value} matches {len(matches)} paths; it must match exactly one"
            )
        value = str(matches[0])
    folder = Path(value)
    if (folder / "dag" / MANIFEST).is_file():
        folder = folder / "dag"
    read_manifest(folder)  # one-line error for a missing or unreadable DAG
    return folder


def _layout_of(env: EnvConfig) -> dict[str, Any]:
    return {"name": env.name, "size": env.size, "layout_seed": env.layout_seed}


def check_dag_fits(manifest: Mapping[str, Any], env: World, folder: Path) -> None:
    """Refuse a DAG discovered on another MDP, naming the first field that differs."""
    here = env.spec_dict()
    for key in LAYOUT_FIELDS:
        theirs = manifest["env"].get(key, _BEFORE_OBS.get(key))
        if theirs != here.get(key):
            raise DAGError(
                f"the DAG {folder} does not fit this env: env {key} is "
                f"{theirs!r} in the DAG, {here.get(key)!r} here"
            )
    state = {"fields": list(env.state_fields), "obs_dim": env.obs_spec.dim}
    for key, value in state.items():
        if manifest["state_spec"].get(key) != value:
            raise DAGError(
                f"the DAG {folder} does not fit this env: state_spec.{key} is "
                f"{manifest['state_spec'].get(key)!r} in the DAG, {value!r} here"
            )
    theirs, ours = manifest["action_spec"].get("primitives"), list(env.action_names)
    if theirs != ours:
        raise DAGError(
            f"the DAG {folder} does not fit this env: action_spec.primitives is "
            f"{theirs!r} in the DAG, {ours!r} here"
        )


def discovery_of(dag: Path) -> dict[str, Any]:
    """How the DAG was discovered, in the terms its ablations vary (``lash evaluate`` labels
    rows by them)."""
    config = read_manifest(dag).get("config") or {}
    skills = config.get("skills") or {}
    return {
        "purpose": skills.get("purpose", "laplacian"),
        "hierarchy": skills.get("hierarchy", "dag"),
        "learner": skills.get("learner"),
        "reward_unit": skills.get("reward_unit", "step"),  # "step" before the key existed
        "explorer": (config.get("explorer") or {}).get("name"),
    }
