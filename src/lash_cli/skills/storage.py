"""On-disk format of a skill DAG: a folder with ``manifest.json`` and ``*.safetensors``.

The manifest names the schema version, the env spec (with layout seed), the state and action
spec, every level's encoder and Q networks (file, architecture, sha256) and every node with its
action set and stats. Weights are safetensors, never pickles, and are checked against their
sha256 before they are parsed. Every file is written to a temporary name
and renamed, and the manifest goes last, so a crash mid-level leaves the previous DAG valid.
Loading checks everything and raises :class:`DAGError` with one line saying what is wrong."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load, save

from lash_cli.core.errors import ConfigError
from lash_cli.core.networks import Encoder, QNetwork, spec_of
from lash_cli.runs import atomic_write_bytes, atomic_write_text
from lash_cli.skills.dag import Level, PlanTable, Skill, SkillDAG

SCHEMA_VERSION = 4
"""2 adds a sha256 per weight file, 3 the plan tables of planned skills, 4 time-aware skills
(``timed``: a head per decisions left); 1 to 3 are still read."""
READABLE_VERSIONS = (1, 2, 3, 4)
FORMAT = "lash-skill-dag"
MANIFEST = "manifest.json"


class DAGError(ConfigError):
    """A DAG folder that cannot be loaded; the message says which file or field is wrong."""


def _level_files(level: Level) -> dict[str, Any]:
    return {
        "encoder": f"level_{level.level}_encoder.safetensors",
        "networks": [f"level_{level.level}_q{i}.safetensors" for i in range(len(level.networks))],
        "plans": [f"level_{level.level}_plan{i}.safetensors" for i in range(len(level.plans))],
    }


def save_dag(dag: SkillDAG, folder: Path, config: dict[str, Any] | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    levels = []
    for level in dag.levels:
        files = _level_files(level)
        encoder_sha = _save_weights(level.encoder, folder / files["encoder"])
        network_sha = [
            _save_weights(net, folder / name)
            for net, name in zip(level.networks, files["networks"], strict=True)
        ]
        levels.append(
            {
                "level": level.level,
                "encoder": {
                    "file": files["encoder"],
                    "arch": level.encoder.arch(),
                    "sha256": encoder_sha,
                },
                "networks": [
                    {"file": name, "arch": net.arch(), "sha256": sha}
                    for net, name, sha in zip(
                        level.networks, files["networks"], network_sha, strict=True
                    )
                ],
                "plans": [
                    {
                        "file": name,
                        "states": len(plan.obs),
                        "sha256": _write_tensors(
                            folder / name,
                            {"obs": torch.from_numpy(plan.obs), "q": torch.from_numpy(plan.q)},
                        ),
                    }
                    for plan, name in zip(level.plans, files["plans"], strict=True)
                ],
                "skills": level.skills,
                "laplacian": level.laplacian,
            }
        )
    nodes: list[dict[str, Any]] = [
        {"id": i, "kind": "primitive", "name": n} for i, n in enumerate(dag.primitive_names)
    ]
    for s in dag.skills:
        nodes.append(
            {
                "id": s.node,
                "kind": "skill",
                "name": dag.node_name(s.node),
                "level": s.level,
                "eigenvector": s.eigenvector,
                "sign": s.sign,
                "actions": list(range(s.n_actions)),
                "option_length": s.option_length,
                "network": s.network,
                "head": s.head,
                "timed": s.timed,
                "reward_scale": s.reward_scale,
                "reward_unit": s.reward_unit,
                "stats": s.stats,
            }
        )
    manifest = {
        "format": FORMAT,
        "schema_version": SCHEMA_VERSION,
        "env": dag.env_spec,
        "state_spec": {
            "fields": list(dag.state_fields),
            "obs_dim": dag.spec.dim,
            "obs_spec": dag.spec.to_dict(),
        },
        "action_spec": {"primitives": list(dag.primitive_names)},
        "levels": levels,
        "nodes": nodes,
        "env_steps": dag.env_steps,
        "config": config or {},
    }
    atomic_write_text(folder / MANIFEST, json.dumps(manifest, indent=2))
    return folder


def _save_weights(module: Any, path: Path) -> str:
    """Write to a temporary file, then rename: a kill never leaves a half-written tensor file.
    Returns the file's sha256 for the manifest."""
    return _write_tensors(path, module.state_dict())


def _write_tensors(path: Path, tensors: dict[str, Any]) -> str:
    data = save({k: v.detach().cpu().contiguous() for k, v in tensors.items()})
    atomic_write_bytes(path, data)
    return hashlib.sha256(data).hexdigest()


def read_manifest(folder: Path) -> dict[str, Any]:
    path = Path(folder) / MANIFEST
    if not Path(folder).is_dir():
        raise DAGError(f"DAG folder {folder} does not exist or is not a folder")
    if not path.is_file():
        raise DAGError(f"{folder} is not a skill DAG: it has no {MANIFEST}")
    try:
        manifest = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise DAGError(f"{path} is unreadable: {e}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise DAGError(f"{path} is not a {FORMAT} manifest (field 'format')")
    version = manifest.get("schema_version")
    if version not in READABLE_VERSIONS:
        raise DAGError(
            f"{path} has schema_version={version!r}; "
            f"this lash reads schema_version {', '.join(map(str, READABLE_VERSIONS))}"
        )
    for key in ("env", "state_spec", "action_spec", "levels", "nodes"):
        if key not in manifest:
            raise DAGError(f"{path} lacks the field '{key}'")
    return manifest


def _load_weights(module: Any, path: Path, sha256: str | None) -> None:
    state = _read_tensors(path, sha256)
    expected = module.state_dict()
    if set(state) != set(expected):
        raise DAGError(f"{path} holds tensors {sorted(state)}, expected {sorted(expected)}")
    for k, v in state.items():
        if tuple(v.shape) != tuple(expected[k].shape):
            raise DAGError(
                f"{path}: tensor '{k}' has shape {tuple(v.shape)}, "
                f"the manifest's architecture needs {tuple(expected[k].shape)}"
            )
    module.load_state_dict(state)
    module.eval()


def _load_plan(path: Path, sha256: str | None, net: QNetwork) -> PlanTable:
    state = _read_tensors(path, sha256)
    if set(state) != {"obs", "q"}:
        raise DAGError(f"{path} holds tensors {sorted(state)}, expected ['obs', 'q']")
    obs, q = state["obs"].numpy(), state["q"].numpy()
    fits = obs.shape[1:] == net.spec.shape and obs.dtype == np.dtype(net.spec.dtype)
    if not fits or q.shape != (len(obs), net.n_heads, net.n_actions):
        raise DAGError(
            f"{path}: obs {tuple(obs.shape)} and q {tuple(q.shape)} do not fit "
            f"{net.n_heads} heads over {net.n_actions} actions on observations {net.spec.shape}"
        )
    return PlanTable(obs=obs, q=q)


def _read_tensors(path: Path, sha256: str | None) -> dict[str, Any]:
    """Verify the file against the manifest's checksum, then parse it as safetensors (never
    as a pickle): a truncated, corrupted or replaced file is refused before it is parsed."""
    if not path.is_file():
        raise DAGError(f"missing weight file {path}")
    try:
        data = path.read_bytes()
    except OSError as e:
        raise DAGError(f"unreadable weight file {path}: {e}") from None
    if sha256 is not None and hashlib.sha256(data).hexdigest() != sha256:
        raise DAGError(
            f"weight file {path} does not match its sha256 in the manifest: "
            "it is truncated, corrupted or was edited"
        )
    try:
        return dict(load(data))
    except (SafetensorError, OSError, ValueError) as e:
        raise DAGError(f"unreadable weight file {path}: {e}") from None


def load_dag(folder: Path | str) -> SkillDAG:
    folder = Path(folder)
    m = read_manifest(folder)
    checked = m["schema_version"] >= 2

    def sha(spec: dict[str, Any]) -> str | None:
        if not checked:
            return None
        value = spec.get("sha256")
        if not isinstance(value, str):
            raise DAGError(f"{folder / MANIFEST}: {spec.get('file')} has no sha256 checksum")
        return value

    try:
        primitives = tuple(m["action_spec"]["primitives"])
        dag = SkillDAG(
            m["env"], primitives, tuple(m["state_spec"]["fields"]), spec_of(m["state_spec"])
        )
        skills_by_node = {n["id"]: n for n in m["nodes"] if n["kind"] == "skill"}
        for n in m["nodes"][: len(primitives)]:
            if n["kind"] != "primitive":
                raise DAGError(f"{folder / MANIFEST}: node {n['id']} should be a primitive")
        for lv in m["levels"]:
            encoder = Encoder.from_arch(lv["encoder"]["arch"])
            _load_weights(encoder, folder / lv["encoder"]["file"], sha(lv["encoder"]))
            networks = []
            for spec in lv["networks"]:
                net = QNetwork.from_arch(spec["arch"])
                _load_weights(net, folder / spec["file"], sha(spec))
                networks.append(net)
            plans = [
                _load_plan(folder / spec["file"], sha(spec), networks[i])
                for i, spec in enumerate(lv.get("plans", []))
            ]
            skills = []
            for node in lv["skills"]:
                n = skills_by_node[node]
                net = networks[n["network"]]
                timed = bool(n.get("timed", False))
                last = n["head"] + (int(n["option_length"]) - 1 if timed else 0)
                if last >= net.n_heads or len(n["actions"]) != net.n_actions:
                    raise DAGError(
                        f"{folder / MANIFEST}: node {node} does not fit network {n['network']}"
                    )
                skills.append(
                    Skill(
                        node=node,
                        level=int(n["level"]),
                        eigenvector=int(n["eigenvector"]),
                        sign=int(n["sign"]),
                        n_actions=len(n["actions"]),
                        option_length=int(n["option_length"]),
                        network=int(n["network"]),
                        head=int(n["head"]),
                        reward_scale=float(n["reward_scale"]),
                        stats=dict(n.get("stats", {})),
                        timed=timed,
                        reward_unit=float(n.get("reward_unit", 1.0)),
                    )
                )
            level = Level(
                level=int(lv["level"]),
                encoder=encoder,
                networks=networks,
                skills=list(lv["skills"]),
                laplacian=lv.get("laplacian", {}),
                plans=plans,
            )
            if skills and skills[0].node != dag.n_nodes:
                raise DAGError(f"{folder / MANIFEST}: level {level.level} nodes are out of order")
            dag.add_level(level, skills)
    except (KeyError, TypeError, ValueError, IndexError) as e:
        if isinstance(e, DAGError):
            raise
        raise DAGError(f"{folder / MANIFEST} is malformed: {type(e).__name__} {e}") from None
    if dag.n_nodes != len(m["nodes"]):
        raise DAGError(
            f"{folder / MANIFEST}: {len(m['nodes'])} nodes listed, levels define {dag.n_nodes}"
        )
    steps = m.get("env_steps")
    dag.env_steps = int(steps) if isinstance(steps, int) and not isinstance(steps, bool) else None
    return dag
