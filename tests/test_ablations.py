"""The ablations of discovery through `lash discover`: each is one override, recorded in the DAG
and in the solve run that uses it, and changes what it says it changes."""

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from conftest import TINY, TINY_TASK, lash
from lash_cli.config.laplacian import LaplacianConfig
from lash_cli.laplacian.trainer import build_encoder
from lash_cli.runs import CHECKPOINT, read_checkpoint
from lash_cli.skills.storage import load_dag

DOORKEY = ["env=doorkey", "env.size=6", "env.max_steps=60", "levels=2"]


def discover(root: Path, name: str, *overrides: str) -> Path:
    out = lash("discover", *DOORKEY, *TINY, *overrides, f"hydra.run.dir={name}", cwd=root)
    assert out.returncode == 0, out.stderr[-3000:]
    return root / name / "dag"


@pytest.fixture(scope="module")
def dags(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("ablations")
    return {
        "default": discover(root, "default"),
        "random": discover(root, "random", "skills.purpose=random"),
        "position": discover(root, "position", "skills.purpose=position"),
        "flat": discover(root, "flat", "skills.hierarchy=flat"),
    }


def test_flat_hierarchy_learns_every_level_over_primitives_only(dags):
    nested, flat = load_dag(dags["default"]), load_dag(dags["flat"])
    assert [s.n_actions for s in nested.skills] == [6] * 4 + [10] * 4
    assert [s.n_actions for s in flat.skills] == [6] * 8
    assert flat.levels[1].networks[0].n_actions == 6
    obs = flat.levels[0].encoder.spec
    assert obs == nested.levels[0].encoder.spec


def test_random_purposes_come_from_the_untrained_encoder_of_the_same_seed(dags):
    cfg = LaplacianConfig.parse(
        {**LaplacianConfig.of("allo").to_dict(), "hidden": [32, 32], "batch_size": 64}
    )
    for name, untrained in (("random", True), ("default", False)):
        encoder = load_dag(dags[name]).levels[1].encoder
        fresh = build_encoder(cfg, encoder.spec, 0 * 1000 + 2, "auto")
        trained, initial = encoder.state_dict(), fresh.state_dict()
        assert trained.keys() == initial.keys()
        same = all(
            torch.equal(trained[k], initial[k])
            for k in trained
            if not k.endswith(("mean", "ready"))  # the centre is fitted to data, not trained
        )
        assert same == untrained, name
    metrics = json.loads((dags["random"].parent / "metrics.json").read_text())
    assert metrics["levels"][0]["laplacian"]["steps"] == 0


def test_position_purposes_read_the_agents_position_only(dags):
    dag = load_dag(dags["position"])
    encoder = dag.levels[0].encoder
    rng = np.random.default_rng(0)
    obs = rng.uniform(-0.5, 1.0, (64, encoder.spec.dim)).astype(np.float32)
    other = obs.copy()
    other[:, 2:] = rng.uniform(0, 1, (64, encoder.spec.dim - 2))  # direction, key, door
    assert np.array_equal(encoder.embed(obs), encoder.embed(other))
    other[:, 0] += 0.1
    assert not np.allclose(encoder.embed(obs), encoder.embed(other))
    out = lash("discover", *DOORKEY, "skills.purpose=position", "env.obs=grid", cwd=dags["flat"])
    assert out.returncode == 2
    assert "skills.purpose=position needs env.obs=compact" in out.stderr.strip()


def test_solve_and_evaluate_name_the_ablation(dags, tmp_path):
    runs = []
    for name in ("default", "random", "flat"):
        out = lash("solve", *TINY_TASK, f"dag={dags[name]}", f"hydra.run.dir={name}", cwd=tmp_path)
        assert out.returncode == 0, out.stderr[-3000:]
        runs.append(str(tmp_path / name))
    found = json.loads((tmp_path / "random" / "metrics.json").read_text())["discovery"]
    assert found == {
        "purpose": "random",
        "hierarchy": "dag",
        "learner": "planned",
        "reward_unit": "decision",
        "explorer": "frontier",
    }
    out = lash(
        "evaluate",
        f"runs=[{','.join(runs)}]",
        "figures=false",
        "resamples=100",
        "hydra.run.dir=ev",
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    rows = json.loads((tmp_path / "ev" / "results.json").read_text())["rows"]
    assert {r["method"] for r in rows} == {
        "LaSH 2-level",
        "LaSH 2-level, random purposes",
        "LaSH 2-level, flat",
    }


@pytest.fixture(scope="module")
def timed_run(tmp_path_factory):
    """A 1-level timed-skill discover run on DoorKey-6 per ``skills.memory``, made once."""
    root = tmp_path_factory.mktemp("timed")
    runs: dict[str, Path] = {}

    def run(memory: str) -> Path:
        if memory not in runs:
            args = ["env=doorkey", "env.size=6", "levels=1", *TINY, "skills.learner=timed"]
            out = lash(
                "discover", *args, f"skills.memory={memory}", f"hydra.run.dir={memory}", cwd=root
            )
            assert out.returncode == 0, out.stderr[-3000:]
            runs[memory] = root / memory
        return runs[memory]

    return run


@pytest.mark.parametrize("memory, stored", [("run", 800), ("phase", 400)])
def test_dqn_skills_replay_what_skills_memory_says(timed_run, memory, stored):
    """Level 1 explores 400 primitive steps, then learns skills for 400: the run's experience
    holds both (skills.memory=run), the skill phase's replay only its own 400 (phase)."""
    from lash_cli.runs import read_checkpoint

    state = read_checkpoint(timed_run(memory) / "checkpoint.safetensors")
    assert state["experience"]["position"][1] == stored
    assert len(state["experience"]["action"]) == stored


def test_replay_coverage_finds_the_replay_s_decisions_and_agrees_with_skill_gap(timed_run):
    """benchmarks/replay_coverage.py maps every replayed decision to a visited state, finds
    optimal decisions the replay holds, counts a skill's optimal decisions as
    benchmarks/skill_gap.py does on the same starts, its refit starts from the level's
    own critic (no further update: the same decisions), and its one-step fits are measured
    against the replay's exact one-step purposes with the critic settings asked for."""
    from test_tables import load

    run = timed_run("run")
    rc = load("replay_coverage")
    got = rc.coverage(run, 8, 0, [0, 50], [50], {"hidden": [16]})
    measured = {k: got[k] for k in ("every_decision", "one_decision_left")}
    assert got["refit"]["0"] == measured
    assert got["one_step"]["own"]["decisions"] == got["one_step"]["50"]["decisions"] == 8 * 4
    assert got["one_step"]["critic"] == {"hidden": [16]}
    for fit in (got["one_step"]["own"], got["one_step"]["50"]):
        assert fit["replay_target_std"] > 0 and fit["rms_error"] >= 0 and fit["mean_spread"] > 0
        assert fit["best_is_skill"] is not None and fit["replay_primitive_rms_error"] >= 0
    # predicting nothing misses by the targets' root mean square, at least their spread
    dag, experience = load_dag(run / "dag"), read_checkpoint(run / CHECKPOINT)["experience"]
    shape = (len(rc.level_purpose(dag)[0]), dag.levels[-1].networks[0].n_actions)
    silent = rc.replay_fit(dag, experience, lambda obs: np.zeros((len(obs), *shape)), 0)
    assert silent["replay_rms_error"] >= silent["replay_target_std"] > 0
    assert got["one_step"]["own"]["replay_rms_error"] < silent["replay_rms_error"]
    # --every-node: each node once from each of M visited states that are not starts
    env_cfg = rc.EnvConfig.parse(dict(rc.OmegaConf.load(run / "config.yaml")["env"]), "env")
    env = rc.make_env(env_cfg, reward_free=True, seed=0)
    truth = rc.GroundTruth(rc.Walker(env, dag, max_node_steps=1000))
    visits = rc.run_visits(run)
    starts = rc.draw_starts(visits, 8, np.random.default_rng(0))
    data = rc.every_node(dag, env, truth, visits, starts, 6, rc.DQNConfig.of("dqn"), 0)
    nodes = dag.levels[-1].networks[0].n_actions
    assert data["position"][1] == 6 * nodes
    assert list(data["action"]) == list(range(nodes)) * 6
    start_obs = {env.obs_of(s).tobytes() for s in starts}
    assert not start_obs & {o.tobytes() for o in data["obs"]}
    with pytest.raises(SystemExit, match="visited only"):
        rc.every_node(dag, env, truth, visits, starts, len(visits), rc.DQNConfig.of("dqn"), 0)
    assert rc.critic_settings(["hidden=[8, 8]"]) == {"hidden": [8, 8]}
    with pytest.raises(SystemExit, match="torso"):
        rc.critic_settings(["torso=mpl"])
    assert got["replay_decisions"] == 800 and got["replay_primitive"] == 1.0
    assert got["replay_states_known"] == 1.0  # one level: its visits are the whole replay's
    every = got["every_decision"]["all"]
    assert 0 < every["held_share"] <= 1
    gaps = load("skill_gap").run_gaps(run, [1], 8, "visits", 0)["1"]
    pooled = np.mean([np.mean(list(g["optimal_decisions_by_left"].values())) for g in gaps])
    assert every["optimal"] == pytest.approx(pooled)


def test_replay_coverage_builds_its_fresh_critic_on_the_convolutions_asked_for():
    """--conv: the fresh one-step critic's cnn torso has the asked convolutions, and networks
    built after it (a DAG's own, loaded from disk) the default stack again."""
    from lash_cli.core import networks
    from lash_cli.core.spaces import ObsSpec
    from test_tables import load

    rc = load("replay_coverage")
    spec = ObsSpec((7, 7, 4), "uint8", "cells")
    default = networks.CONV

    def convs(net: torch.nn.Module) -> list[tuple[int, int]]:
        layers = [m for m in net.modules() if isinstance(m, torch.nn.Conv2d)]
        return [(m.out_channels, m.stride[0]) for m in layers]

    with rc.conv_stack(rc.parse_conv("4:1,8:2")):
        asked = rc.Critic(spec, 5, 2, rc.DQNConfig.of("dqn"), 0)
    assert convs(asked.q) == convs(asked.target) == [(4, 1), (8, 2)]
    assert networks.CONV is default  # restored
    assert convs(networks.QNetwork(spec, 5, 2, [16], "cnn")) == list(default)


def test_timed_skills_reward_a_level_in_units_of_its_longest_decision(tmp_path):
    """skills.reward_unit=decision divides level l's eigen-purpose by L^(l-1) more than step
    does, and only there: level 1, and the planned learner, are the same."""
    timed = ["skills.learner=timed", "option_length=3"]
    scales = {}
    for unit in ("decision", "step"):
        dag = load_dag(discover(tmp_path, unit, *timed, f"skills.reward_unit={unit}"))
        by_level = [[s.reward_scale for s in dag.skills if s.level == lv] for lv in (1, 2)]
        scales[unit] = np.array(by_level)
        # kept in the DAG, so Alg. 2's skill values stay in one-step units at every level
        assert [s.reward_unit for s in dag.skills] == [1.0] * 4 + [
            3.0 if unit == "decision" else 1.0
        ] * 4
    assert np.allclose(scales["decision"][0], scales["step"][0])
    assert np.allclose(scales["decision"][1], 3 * scales["step"][1])
    planned = load_dag(discover(tmp_path, "planned", "option_length=3", "skills.reward_unit=step"))
    default = load_dag(discover(tmp_path, "planned_decision", "option_length=3"))
    assert [s.reward_scale for s in planned.skills] == [s.reward_scale for s in default.skills]
