"""`lash solve` and `lash baseline` through the `lash` command: every method writes the
metrics contract, figures and TensorBoard scalars; bad input is one line and overwrites nothing."""

import hashlib
import json
from pathlib import Path

import pytest

from conftest import ENV, TINY, TINY_TASK, lash

CONTRACT = {
    "method",
    "env",
    "seed",
    "success",
    "first_success_step",
    "first_success_step_total",
    "pretrain_env_steps",
    "final_success_rate",
    "final_mean_return",
    "curve",
    "status",
    "budget",
}
TB_TAGS = {
    "charts/episodic_return",
    "charts/episodic_length",
    "charts/SPS",
    "losses/td_loss",
    "losses/q_values",
}


@pytest.fixture(scope="module")
def dag(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("discover")
    out = lash("discover", *ENV, "levels=2", *TINY, "hydra.run.dir=run", cwd=root)
    assert out.returncode == 0, out.stderr
    return root / "run" / "dag"


def tags(run: Path) -> set[str]:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    acc = EventAccumulator(str(run / "tensorboard"))
    acc.Reload()
    return set(acc.Tags()["scalars"])


def check_run(run: Path, method: str, learns: bool) -> dict:
    m = json.loads((run / "metrics.json").read_text())
    assert set(m) >= CONTRACT, CONTRACT - set(m)
    assert m["method"] == method and m["status"] == "complete"
    assert m["env"]["size"] == 6 and m["env"]["layout_seed"] == 0
    assert m["env_steps"] >= 400 and m["budget"] == 400
    assert len(m["curve"]["step"]) == m["episodes"] == len(m["curve"]["return"])
    assert 0 <= m["final_success_rate"] <= 1
    if m["success"]:
        assert 0 < m["first_success_step"] <= m["env_steps"]
        assert m["first_success_step_total"] == m["first_success_step"] + m["pretrain_env_steps"]
    assert (run / "visitation.png").stat().st_size > 1000
    assert (run / "value_function.png").exists() == learns
    expected = TB_TAGS if learns else TB_TAGS - {"losses/td_loss", "losses/q_values"}
    assert expected <= tags(run)
    return m


@pytest.mark.parametrize(
    "baseline, extra",
    [
        ("dqn", []),
        ("rnd", ["baseline.hidden=[32]"]),
        ("dceo", ["baseline.laplacian.hidden=[32]", "baseline.laplacian.batch_size=32"]),
        ("random", []),
        ("frontier", []),
    ],
)
def test_each_baseline_writes_the_metrics_contract(run_lash, tmp_path, baseline, extra):
    out = run_lash("baseline", f"baseline={baseline}", *TINY_TASK, *extra, "hydra.run.dir=run")
    assert out.returncode == 0, out.stderr
    m = check_run(tmp_path / "run", baseline, learns=baseline not in ("random", "frontier"))
    assert m["pretrain_env_steps"] == 0 and m["actions"] == "primitives"


def task_run(run_lash, folder: Path, name: str, *args: str) -> dict:
    """``lash <args[0]>`` on the tiny task, ``args[1:]`` overriding it, in ``folder/name``:
    its metrics.json."""
    out = run_lash(*args[:1], *TINY_TASK, *args[1:], f"hydra.run.dir={name}")
    assert out.returncode == 0, out.stderr
    return json.loads((folder / name / "metrics.json").read_text())


def test_the_frontier_explorer_opens_the_door_before_the_random_walk(run_lash, tmp_path):
    first = {}
    for baseline in ("random", "frontier"):
        m = task_run(
            run_lash, tmp_path, baseline, "baseline", f"baseline={baseline}", "budget=3000"
        )
        assert m["success"], baseline
        first[baseline] = m["first_success_step"]
    assert first["frontier"] < first["random"], first


def test_solve_augmented_and_random_walk(run_lash, tmp_path, dag):
    out = run_lash("solve", f"dag={dag}", *TINY_TASK, "hydra.run.dir=a")
    assert out.returncode == 0, out.stderr
    m = check_run(tmp_path / "a", "lash", learns=True)
    n_skills = len(json.loads((dag / "manifest.json").read_text())["nodes"]) - 6
    assert m["n_actions"] == 6 + n_skills and m["levels"] == 2
    assert (
        m["pretrain_env_steps"]
        == json.loads((dag.parent / "metrics.json").read_text())["pretrain_env_steps"]
    )
    out = run_lash(
        "solve",
        f"dag={dag}",
        *TINY_TASK,
        "solve.mode=random_walk",
        "solve.levels=1",
        "solve.actions=options",
        "hydra.run.dir=b",
    )
    assert out.returncode == 0, out.stderr
    m = check_run(tmp_path / "b", "lash_random_walk", learns=False)
    assert m["levels"] == 1 and m["actions"] == "options" and m["n_actions"] == 4


def test_solve_explore_frontier_directs_the_epsilon_share_of_decisions(run_lash, tmp_path, dag):
    """With ε = 1 throughout every decision is exploratory, so no network choice enters: the
    frontier explorer over the primitives opens the door sooner than the uniform choice. The
    latent frontier plans over cells of the DAG's embedding once they are calibrated;
    ``solve.uniform_share`` leaves a share of the frontier's decisions uniform."""
    first, ran = {}, {}
    for name, explore, share in (
        ("epsilon", "epsilon", 0.0),
        ("frontier", "frontier", 0.0),
        ("latent", "latent", 0.0),
        ("mixed", "frontier", 0.5),
    ):
        m = task_run(
            run_lash,
            tmp_path,
            name,
            "solve",
            f"dag={dag}",
            "train.epsilon_end=1.0",
            "solve.actions=primitives",
            f"solve.explore={explore}",
            f"solve.uniform_share={share}",
            "solve.latent.calibrate=50",
        )
        assert m["explore"] == explore and m["uniform_share"] == share
        first[name], ran[name] = m["first_success_step"] or m["budget"] + 1, m
    assert first["frontier"] < first["epsilon"], first
    control = task_run(  # without a DAG: an untrained encoder's cells
        run_lash, tmp_path, "control", "baseline", "baseline=latent",
        "train.epsilon_end=1.0", "baseline.latent.calibrate=50",
    )  # fmt: skip
    assert control["explore"] == "latent" and control["levels"] == 0
    assert "latent_cells" not in ran["frontier"]
    for m in (ran["latent"], control):
        cells = m["latent_cells"]
        assert cells["cells"] > 1 and cells["pairs"] > cells["cells"], cells
    runs = f"runs=[{','.join(str(tmp_path / n) for n in [*ran, 'control'])}]"
    out = run_lash("evaluate", runs, "figures=false", "resamples=200", "hydra.run.dir=ev")
    assert out.returncode == 0, out.stderr
    rows = json.loads((tmp_path / "ev" / "results.json").read_text())["rows"]
    assert {r["method"] for r in rows} == {
        "LaSH 2-level (primitives)",
        "LaSH 2-level (primitives), frontier task exploration",
        "LaSH 2-level (primitives), latent task exploration",
        "LaSH 2-level (primitives), frontier task exploration (50% uniform)",
        "DQN, latent task exploration (untrained cells)",
    }


def test_the_planned_task_policy_holds_the_reward_it_found(run_lash, tmp_path, dag):
    """solve.mode=planned, and its control without skills (baseline=frontier_planned): the
    final policy is value iteration's on the run's outcomes, so a door opened once is opened
    again from the start, unlike the random walk's."""
    runs = {
        "random": ("baseline", "baseline=random"),
        "planned": ("solve", f"dag={dag}", "solve.mode=planned", "solve.explore=frontier"),
        "control": ("baseline", "baseline=frontier_planned"),
    }
    m = {}
    for name, args in runs.items():
        m[name] = task_run(run_lash, tmp_path, name, *args, "train.eval_episodes=10")
        assert m[name]["success"], name
    assert m["planned"]["mode"] == m["control"]["mode"] == "planned"
    assert m["control"]["explore"] == "frontier" and m["control"]["actions"] == "primitives"
    assert (tmp_path / "planned" / "value_function.png").is_file()
    assert m["planned"]["final_success_rate"] >= 0.8, m["planned"]["eval"]
    assert m["control"]["final_success_rate"] >= 0.8, m["control"]["eval"]
    assert m["random"]["final_success_rate"] < 0.5, m["random"]["eval"]


def test_seeded_run_is_reproduced_exactly_and_seeds_differ(run_lash, tmp_path, dag):
    def result(seed: int, name: str) -> tuple[dict, str]:
        out = run_lash("solve", f"dag={dag}", *TINY_TASK, f"seed={seed}", f"hydra.run.dir={name}")
        assert out.returncode == 0, out.stderr
        m = json.loads((tmp_path / name / "metrics.json").read_text())
        for key in ("train_seconds", "wall_seconds", "sps"):
            m.pop(key)
        return m, (tmp_path / name / "visitation.csv").read_text()

    first, again, other = result(3, "a"), result(3, "b"), result(4, "c")
    assert first == again  # metrics.json and every state's visit count
    assert first[1] != other[1]


def digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            h.update(p.name.encode() + p.read_bytes())
    return h.hexdigest()


def test_bad_task_input_is_one_line_and_overwrites_nothing(
    run_lash, tmp_path, dag, capsys, monkeypatch
):
    """Each case through ``main`` in this process (the executable's entry point, without a new
    interpreter per case); the first and the last two through the executable itself."""
    from lash_cli.cli import main

    monkeypatch.chdir(tmp_path)
    before = digest(dag.parent)
    cases = [
        ([f"dag={tmp_path / 'missing'}"], "does not exist"),
        (["dag=latest", "runs_root=empty"], "dag=latest: no discover run"),
        ([f"dag={dag}", "env.size=7"], "env size is 6 in the DAG, 7 here"),
        ([f"dag={dag}", "env.layout_seed=3"], "env layout_seed is 0 in the DAG, 3 here"),
        ([f"dag={dag}", "solve.levels=5"], "solve.levels=5 is invalid"),
        ([f"dag={dag}", "solve.actions=sideways"], "solve.actions='sideways' is unknown"),
        (
            [f"dag={dag}", "solve.mode=random_walk", "solve.explore=frontier"],
            "solve.mode=random_walk has none: leave solve.explore=epsilon",
        ),
        (
            [f"dag={dag}", "solve.actions=options", "solve.explore=frontier"],
            "solve.actions=options leaves out: use solve.actions=augmented or primitives",
        ),
        (
            [f"dag={dag}", "solve.uniform_share=0.5"],
            "solve.explore=epsilon is uniform already: set solve.explore=frontier or latent",
        ),
        (
            [f"dag={dag}", "solve.explore=latent", "solve.uniform_share=1.5"],
            "solve.uniform_share=1.5 is invalid",
        ),
        (
            [f"dag={dag}", "solve.latent.name=random"],
            "solve.latent.name=random is invalid: must be latent",
        ),
        (
            [f"dag={dag}", "solve.explore=latent", "solve.latent.dims=40"],
            "solve.latent.dims=40 is invalid: the DAG's encoder has",
        ),
        ([f"dag={dag}", "budget=-5"], "budget=-5 is invalid"),
        ([f"dag={dag}", "budget=abc"], "budget='abc' is invalid: must be an integer"),
        ([f"dag={dag}", "train.eval_epsilon=2"], "train.eval_epsilon=2.0 is invalid"),
        (
            [f"dag={dag}", "agent.replay=sorted"],
            "agent.replay='sorted' is unknown: allowed prioritized, uniform",
        ),
    ]
    out = run_lash("solve", *TINY_TASK, *cases[0][0])
    assert (
        out.returncode == 2
        and out.stderr.strip()
        == f"lash solve: DAG folder {tmp_path / 'missing'} does not exist or is not a folder"
    )
    for overrides, message in cases:
        capsys.readouterr()
        assert main(["solve", *TINY_TASK, *overrides]) == 2, overrides
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], (overrides, lines)
    out = run_lash("baseline", "baseline=ppo", *TINY_TASK)
    assert out.returncode == 2 and "baseline=ppo is unknown" in out.stderr
    out = run_lash("solve", "baseline=dqn", *TINY_TASK)
    assert out.returncode == 2 and "baseline is not a config group of lash solve" in out.stderr
    assert digest(dag.parent) == before


def test_equal_total_gives_a_baseline_the_dags_discovery_steps(run_lash, tmp_path, dag):
    discovery = json.loads((dag / "manifest.json").read_text())["env_steps"]
    for name, extra in (("plain", []), ("total", [f"equal_total={dag.parent}"])):
        out = run_lash("baseline", "baseline=random", *TINY_TASK, *extra, f"hydra.run.dir={name}")
        assert out.returncode == 0, out.stderr
    m = json.loads((tmp_path / "total" / "metrics.json").read_text())
    assert m["budget"] == 400 + discovery and m["env_steps"] >= 400 + discovery
    assert m["equal_total"] == {"dag": str(dag), "discovery_env_steps": discovery}
    assert m["pretrain_env_steps"] == 0
    runs = f"runs=[{tmp_path / 'plain'},{tmp_path / 'total'}]"
    out = run_lash("evaluate", runs, "figures=false", "resamples=200", "hydra.run.dir=ev")
    assert out.returncode == 0, out.stderr
    rows = json.loads((tmp_path / "ev" / "results.json").read_text())["rows"]
    budgets = {r["method"]: r["budget"] for r in rows}
    assert budgets == {
        "Primitives (random walk)": 400,
        "Primitives (random walk) at equal total steps": 400 + discovery,
    }
    out = run_lash("baseline", "baseline=random", *TINY_TASK, f"equal_total={dag}", "env.size=7")
    assert out.returncode == 2 and "env size is 6 in the DAG, 7 here" in out.stderr


def test_equal_total_takes_the_discovery_steps_as_a_number(run_lash, tmp_path, dag):
    """A DAG no longer at hand: its discovery steps given directly make the same budget."""
    discovery = json.loads((dag / "manifest.json").read_text())["env_steps"]
    for name, spec in (("dag", str(dag)), ("number", str(discovery))):
        out = run_lash(
            "baseline",
            "baseline=random",
            *TINY_TASK,
            f"equal_total={spec}",
            f"hydra.run.dir={name}",
        )
        assert out.returncode == 0, out.stderr
    by_dag, by_number = (
        json.loads((tmp_path / n / "metrics.json").read_text()) for n in ("dag", "number")
    )
    assert by_number["equal_total"] == {"dag": None, "discovery_env_steps": discovery}
    for key in ("budget", "env_steps", "first_success_step", "final_success_rate"):
        assert by_number[key] == by_dag[key], key
    for bad, message in (
        ("-1", "equal_total=-1 is invalid: must be a DAG folder or a number"),
        ("1.5", "equal_total=1.5 is invalid: must be a string or an integer"),
    ):
        out = run_lash("baseline", "baseline=random", *TINY_TASK, f"equal_total={bad}")
        assert out.returncode == 2 and message in out.stderr, out.stderr


def test_options_with_an_empty_dag_is_refused(run_lash, tmp_path):
    from lash_cli.config.env import EnvConfig
    from lash_cli.envs import make_env
    from lash_cli.skills.dag import SkillDAG
    from lash_cli.skills.storage import save_dag

    env = make_env(EnvConfig.of("doorkey", size=6), reward_free=True)
    empty = save_dag(
        SkillDAG(env.spec_dict(), env.action_names, env.state_fields, env.obs_spec),
        tmp_path / "empty",
    )
    out = run_lash("solve", *TINY_TASK, f"dag={empty}", "solve.actions=options")
    assert out.returncode == 2
    assert "solve.actions=options needs skills" in out.stderr.strip()


def test_evaluate_draws_every_figure_for_a_tiny_discover_and_solve(run_lash, tmp_path, dag):
    for cmd, name in (("solve", "s"), ("baseline", "b")):
        extra = [f"dag={dag}"] if cmd == "solve" else []
        out = run_lash(cmd, *TINY_TASK, *extra, f"hydra.run.dir={name}")
        assert out.returncode == 0, out.stderr
    runs = f"runs=[{dag.parent},{tmp_path / 's'},{tmp_path / 'b'}]"
    out = run_lash("evaluate", runs, "walk_steps=300", "resamples=200", "hydra.run.dir=ev")
    assert out.returncode == 0, out.stderr
    figures = {p.name for p in (tmp_path / "ev" / "figures").glob("*.png")}
    env = "doorkey_6_open_door_t_60"
    expected = {
        f"{env}_curves.png",
        f"{env}_success_steps.png",
        f"{env}_front.png",
        f"{env}_lash_2_level_visitation.png",
        f"{env}_dqn_visitation.png",
        "doorkey6_0_seed0_random_walks.png",
        *(
            f"doorkey6_0_seed0_{kind}_level{lv}.png"
            for kind in ("eigenvectors", "skills")
            for lv in (1, 2)
        ),
    }
    assert expected <= figures, expected - figures
    rows = json.loads((tmp_path / "ev" / "results.json").read_text())["rows"]
    assert {r["method"] for r in rows} == {"LaSH 2-level", "DQN"}


def test_greedy_trace_follows_a_finished_runs_policy_and_refuses_one_without_q(tmp_path):
    """benchmarks/greedy_trace.py: the greedy decisions from a run's last checkpoint with their
    Q values, then the success at ε = 0 and at the run's evaluation ε."""
    import re
    import subprocess
    import sys

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "greedy_trace.py"
    for name in ("dqn", "random"):
        out = lash(
            "baseline", f"baseline={name}", *TINY_TASK, f"hydra.run.dir={name}", cwd=tmp_path
        )
        assert out.returncode == 0, out.stderr[-3000:]
    run = [sys.executable, str(script), "--decisions", "3", "--episodes", "2"]
    traced = subprocess.run([*run, str(tmp_path / "dqn")], capture_output=True, text=True)
    assert traced.returncode == 0, traced.stderr[-3000:]
    lines = traced.stdout.splitlines()
    decisions = [x for x in lines if re.match(r"\d+: ", x)]
    assert 1 <= len(decisions) <= 3 and decisions[0].startswith("0: ")
    assert all(len(re.findall(r"\w+=-?\d+\.\d{3}", x)) == 4 and "stayed" in x for x in decisions)
    assert [x.split(":")[0] for x in lines[-2:]] == ["ε=0.0", "ε=0.05"]
    assert all(x.endswith("/2 episodes solved") for x in lines[-2:])
    refused = subprocess.run([*run, str(tmp_path / "random")], capture_output=True, text=True)
    assert refused.returncode == 1 and "has no Q values" in refused.stderr
