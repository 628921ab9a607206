"""The `lash` command: dispatch and help (through the installed executable), completion, bad
input, end-to-end discover."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from conftest import TINY
from lash_cli.skills.storage import load_dag


def test_top_level_help_lists_commands(run_lash):
    out = run_lash("--help", process=True)
    assert out.returncode == 0 and "discover" in out.stdout


def test_unknown_command_is_one_line(run_lash):
    out = run_lash("dicsover", process=True)
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "discover" in out.stderr


def test_command_help_and_cfg_job(run_lash):
    helped = run_lash("discover", "--help")
    assert helped.returncode == 0
    assert "explorer: frontier, greedy, latent, novelty, random" in helped.stdout
    cfg = run_lash("discover", "--cfg", "job", "levels=5")
    assert cfg.returncode == 0 and "levels: 5" in cfg.stdout


def test_shell_completion_sees_through_the_subcommand(tmp_path):
    from conftest import lash

    env_line = {"COMP_LINE": "lash discover env=", "COMP_POINT": "18"}
    os.environ.update(env_line)
    try:
        out = lash("-sc", "query=bash", cwd=tmp_path, process=True)
    finally:
        for k in env_line:
            os.environ.pop(k)
    assert "env=fourrooms" in out.stdout and "env=doorkey" in out.stdout


@pytest.mark.parametrize(
    "overrides, key",
    [
        (["levels=0"], "levels=0"),
        (["option_length=0"], "option_length=0"),
        (["skills_per_level=15"], "skills_per_level=15"),
        (["laplacian.d=3", "skills_per_level=5"], "skills_per_level=5"),
        (["env=nowhere"], "env=nowhere"),
        (["explorer=lazy"], "explorer=lazy"),
        (["explorer=latent", "explorer.dims=8"], "explorer.dims=8 is invalid: must be in 1..7"),
        (["explorer=latent", "explorer.cell=0"], "explorer.cell=0"),
        (["skills.memory=phase"], "skills.memory=phase needs skills.learner=dqn or timed"),
        (["env=doorkey", "env.size=3"], "env.size=3"),
        (["env.size=12"], "env.size=12"),
        (["laplacian.objective=pca"], "laplacian.objective"),
        (["skills.network=shared"], "skills.network"),
        (["foo=1"], "unknown key foo"),
        (["laplacian.dd=3"], "unknown key laplacian.dd"),
        (["torch_threads=0"], "torch_threads=0"),
        (["torch_threads=auto"], "torch_threads"),
        (["agent.lr=abc"], "agent.lr='abc' is invalid: must be a number"),
        (["levels=abc"], "levels='abc' is invalid: must be an integer"),
        (["skills.steps=1.5"], "skills.steps=1.5 is invalid: must be an integer"),
        (["agent.hidden=[a]"], "agent.hidden=['a'] is invalid: must be a list of integers"),
        (["agent.gamma=1.5"], "agent.gamma=1.5 is invalid"),
    ],
)
def test_bad_input_is_a_one_line_error_before_any_work(run_lash, tmp_path, overrides, key):
    out = run_lash("discover", *overrides, f"hydra.run.dir={tmp_path / 'run'}")
    assert out.returncode == 2, out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and key in lines[0], out.stderr
    assert not (tmp_path / "run" / "dag").exists()


@pytest.mark.parametrize("command", ["solve", "baseline"])
def test_a_discover_preset_given_to_a_task_command_names_the_task_preset(run_lash, command):
    out = run_lash(command, "experiment=paper_doorkey")
    assert out.returncode == 2
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "experiment=doorkey16_short" in lines[0], out.stderr


def _tags(run: Path) -> set[str]:
    events = EventAccumulator(str(run / "tensorboard"))
    events.Reload()
    return set(events.Tags()["scalars"])


def test_tiny_fourrooms_discover_writes_a_complete_run_folder(run_lash, tmp_path):
    run = tmp_path / "run"
    out = run_lash("discover", "levels=2", *TINY, f"hydra.run.dir={run}")
    assert out.returncode == 0, out.stderr[-3000:]
    assert "skill DAG" in out.stdout
    metrics = json.loads((run / "metrics.json").read_text())
    assert metrics["status"] == "complete" and len(metrics["levels"]) == 2
    assert metrics["pretrain_env_steps"] >= 2 * (400 + 400)
    dag = load_dag(run / "dag")
    assert dag.n_levels == 2 and dag.n_nodes == 4 + 4 + 4
    assert [s.n_actions for s in dag.skills] == [4] * 4 + [8] * 4
    with (run / "level_2" / "eigenvectors.csv").open() as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["x", "y", *(f"f{i}" for i in range(1, 9))] and len(rows) == 1 + 260
    assert (run / ".hydra" / "config.yaml").is_file()
    assert {"charts/SPS", "laplacian/overlap", "skills/fit_agreement", "losses/laplacian"} <= _tags(
        run
    )


@pytest.mark.parametrize("learner", ["dqn", "timed", "planned"])
def test_tiny_doorkey_discover_with_separate_networks(run_lash, tmp_path, learner):
    run = tmp_path / "run"
    out = run_lash(
        "discover",
        "env=doorkey",
        "env.size=5",
        "levels=1",
        "skills.network=separate",
        f"skills.learner={learner}",
        "explorer=greedy",
        *TINY,
        f"hydra.run.dir={run}",
    )
    assert out.returncode == 0, out.stderr[-3000:]
    dag = load_dag(run / "dag")
    assert len(dag.levels[0].networks) == 4 and dag.n_primitives == 6
    assert len(dag.levels[0].plans) == (4 if learner == "planned" else 0)
    assert ("losses/td_loss" in _tags(run)) == (learner != "planned")
    timed = learner == "timed"  # a head per decisions left, kept on disk
    assert [s.timed for s in dag.skills] == [timed] * 4
    assert {net.n_heads for net in dag.levels[0].networks} == {5 if timed else 1}
    header = (run / "level_1" / "eigenvectors.csv").read_text().splitlines()[0]
    assert header.startswith("x,y,dir,has_key,door_open,f1,")


def test_two_seed_joblib_multirun(run_lash, tmp_path):
    sweep = tmp_path / "sweep"
    out = run_lash(
        "discover",
        "-m",
        "seed=0,1",
        "hydra/launcher=joblib",
        "hydra.launcher.n_jobs=2",
        "levels=1",
        *TINY,
        f"hydra.sweep.dir={sweep}",
        timeout=600,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    runs = sorted(p.parent for p in sweep.glob("*/metrics.json"))
    assert [p.name for p in runs] == ["0_seed0", "1_seed1"]
    seeds = [json.loads((p / "metrics.json").read_text())["seed"] for p in runs]
    assert seeds == [0, 1]
    assert all((p / "dag" / "manifest.json").is_file() for p in runs)


REFUSED_BEFORE_TORCH = [
    ("discover", "levels=0"),
    ("discover", "option_length=0"),
    ("discover", "laplacian.d=1"),
    ("discover", "explorer=greedy", "explorer.epsilon=2"),
    ("discover", "env.max_steps=0"),
    ("discover", "skills.epsilon_end=-0.1"),
    ("solve", "budget=-5"),
    ("solve", "train.eval_epsilon=2"),
    ("baseline", "baseline=dqn", "agent.gamma=0"),
    ("baseline", "baseline=rnd", "baseline.lr=-1"),
    ("baseline", "baseline=dceo", "baseline.termination=0"),
]


@pytest.mark.parametrize("args", REFUSED_BEFORE_TORCH, ids=" ".join)
def test_bad_values_are_refused_before_torch_or_minigrid_is_imported(tmp_path, args):
    """The schema is torch-free, so a bad value costs Python, Hydra and a compose: under a
    second (docs/reliability.md times it), where importing torch alone takes about one."""
    probe = (
        "import sys; from lash_cli.cli import main; "
        f"rc = main({list(args)!r} + ['hydra.run.dir={tmp_path / 'run'}']); "
        "heavy = sorted(m for m in ('torch', 'minigrid', 'scipy') if m in sys.modules); "
        "print(rc, heavy)"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, cwd=tmp_path
    )
    assert out.stdout.strip() == "2 []", out.stdout + out.stderr
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
