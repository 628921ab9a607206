"""Faults after a run started: non-finite numbers, unwritable or full disks. Each is one line
on stderr, exit status 3 (2 for a folder refused before work), and nothing written is lost."""

import errno
import json
import os

import pytest

from conftest import TINY, TINY_TASK
from lash_cli.commands import user_errors
from lash_cli.core.errors import ConfigError
from lash_cli.runs import CHECKPOINT, atomic_write_text, read_checkpoint, write_checkpoint


def test_non_finite_td_loss_stops_the_task_with_its_phase(run_lash, tmp_path):
    out = run_lash("baseline", *TINY_TASK, "agent.lr=1e30", "hydra.run.dir=run")
    assert out.returncode == 3
    line = out.stderr.strip()
    assert "\n" not in line and "dqn task phase: losses/td_loss is " in line
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["status"] == "failed" and "losses/td_loss" in m["error"]
    assert m["env_steps"] > 0 and "curve" in m


def test_non_finite_laplacian_loss_names_level_and_phase(run_lash, tmp_path):
    out = run_lash(
        "discover", *TINY, "env=doorkey", "env.size=6", "laplacian.lr=1e30", "hydra.run.dir=run"
    )
    assert out.returncode == 3
    assert "level 1 laplacian: losses/laplacian is nan" in out.stderr.strip()
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["status"] == "failed" and m["error"].startswith("level 1 laplacian")


def test_unwritable_run_folder_is_refused_before_work(run_lash):
    out = run_lash("baseline", *TINY_TASK, "hydra.run.dir=/proc/lash/run")
    assert out.returncode == 2
    assert "cannot create the run folder /proc/lash/run" in out.stderr.strip()


def test_a_failed_write_keeps_the_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "metrics.json"
    atomic_write_text(path, "old\n")

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(os, "replace", full)
    with pytest.raises(OSError):
        atomic_write_text(path, "new\n")
    assert path.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["metrics.json"]  # no temporary left


def test_disk_errors_become_one_line_with_status_3(capsys):
    with pytest.raises(SystemExit) as e, user_errors("solve"):
        raise OSError(errno.ENOSPC, "No space left on device", "/runs/metrics.json")
    assert e.value.code == 3
    err = capsys.readouterr().err.strip()
    assert err == "lash solve: stopped: cannot write (/runs/metrics.json): No space left on device"


def _start(tmp_path, *args):
    import signal
    import subprocess
    import sys
    from pathlib import Path

    lash = str(Path(sys.executable).with_name("lash"))

    def default_sigint() -> None:  # a shell's background job inherits SIGINT ignored
        signal.signal(signal.SIGINT, signal.SIG_DFL)

    return subprocess.Popen(
        [lash, *args],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=default_sigint,
    )


def _wait_for(path, timeout=120.0):
    import time

    end = time.time() + timeout
    while not path.exists():
        assert time.time() < end, f"{path} never appeared"
        time.sleep(0.2)


def test_sigterm_stops_a_task_run_with_a_clear_message(tmp_path):
    import signal

    proc = _start(tmp_path, "baseline", *TINY_TASK, "budget=10000000", "hydra.run.dir=run")
    _wait_for(tmp_path / "run" / "metrics.json")
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=180)
    assert proc.returncode == 130
    assert err.strip() == "lash baseline: interrupted (SIGTERM); metrics.json says what completed"
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["status"] == "interrupted" and m["error"] == "interrupted in task phase"


def test_sigint_during_discover_keeps_the_completed_levels(tmp_path):
    import signal

    from lash_cli.skills.storage import load_dag

    # each level takes seconds and 19 are left when level 1 is saved: the signal always lands
    # mid-run, and a run that finished first fails the test instead of passing it
    args = [*TINY, "levels=20", "hydra.run.dir=run"]
    proc = _start(tmp_path, "discover", *args)
    _wait_for(tmp_path / "run" / "dag" / "manifest.json")
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=180)
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert proc.returncode == 130 and "interrupted (SIGINT)" in err
    assert m["status"] == "interrupted"
    assert load_dag(tmp_path / "run" / "dag").n_levels == len(m["levels"]) >= 1


def _without_times(levels):
    drop = {"seconds", "train_seconds", "seconds_per_step"}
    out = []
    for lv in levels:
        lv = {k: v for k, v in lv.items() if k not in drop}
        lv["laplacian"] = {k: v for k, v in lv["laplacian"].items() if k not in drop}
        out.append(lv)
    return out


def _weights(folder):
    m = json.loads((folder / "manifest.json").read_text())
    return [(lv["encoder"]["sha256"], [n["sha256"] for n in lv["networks"]]) for lv in m["levels"]]


@pytest.mark.parametrize(
    "method",
    [
        ["explorer=frontier"],  # the tables: outcome model, plans
        ["explorer=latent", "explorer.calibrate=50", "skills.learner=timed"],  # the networks
    ],
    ids=["tables", "networks"],
)
def test_interrupted_and_resumed_discover_equals_an_uninterrupted_run(run_lash, tmp_path, method):
    import signal

    args = [*TINY, "env=doorkey", "env.size=6", "levels=3", "skills.steps=3000", *method]
    out = run_lash("discover", *args, "hydra.run.dir=whole")
    assert out.returncode == 0, out.stderr
    proc = _start(tmp_path, "discover", *args, "hydra.run.dir=cut")
    _wait_for(tmp_path / "cut" / "checkpoint.safetensors")  # level 1 is complete
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=180)
    cut = json.loads((tmp_path / "cut" / "metrics.json").read_text())
    assert cut["status"] == "interrupted" and 1 <= len(cut["levels"]) < 3
    ckpt = tmp_path / "cut" / CHECKPOINT
    state = read_checkpoint(ckpt)
    write_checkpoint(ckpt, {**state, "elapsed": state["elapsed"] + 3600.0})  # an hour before it
    out = run_lash("discover", *args, "resume=true", "hydra.run.dir=cut")
    assert out.returncode == 0, out.stderr
    assert f"resumed {tmp_path / 'cut'} after level {len(cut['levels'])}" in " ".join(
        out.stdout.split()
    )
    whole = json.loads((tmp_path / "whole" / "metrics.json").read_text())
    resumed = json.loads((tmp_path / "cut" / "metrics.json").read_text())
    assert resumed["status"] == "complete" and resumed["env_steps"] == whole["env_steps"]
    assert resumed["wall_seconds"] > 3600.0 > whole["wall_seconds"]
    assert _without_times(resumed["levels"]) == _without_times(whole["levels"])
    assert _weights(tmp_path / "cut" / "dag") == _weights(tmp_path / "whole" / "dag")


def test_resume_with_another_config_is_refused(run_lash, tmp_path):
    args = [*TINY, "env=doorkey", "env.size=6", "levels=1"]
    assert run_lash("discover", *args, "hydra.run.dir=r").returncode == 0
    out = run_lash("discover", *args, "seed=5", "resume=true", "hydra.run.dir=r")
    assert out.returncode == 2
    assert "resume=true: seed was 0 in" in out.stderr and "it is 5 now" in out.stderr
    out = run_lash("discover", *args, "env.size=7", "resume=true", "hydra.run.dir=r")
    assert "resume=true: env.size was 6 in" in out.stderr and "it is 7 now" in out.stderr


def test_resume_names_a_key_newer_than_the_checkpoint(tmp_path):
    """A checkpoint written before a config key existed: the refusal names that key."""
    from lash_cli.runs import CHECKPOINT_VERSION, open_checkpoint

    old = {"seed": 0, "agent": {"lr": 0.001}}
    write_checkpoint(tmp_path / CHECKPOINT, {"version": CHECKPOINT_VERSION, "config": old})
    assert open_checkpoint(tmp_path, old) is not None
    with pytest.raises(ConfigError, match=r"agent\.operator is not in the checkpoint of"):
        open_checkpoint(tmp_path, {**old, "agent": {"lr": 0.001, "operator": "bellman"}})


@pytest.mark.parametrize(
    "method, extra",
    [
        ("dqn", []),
        ("rnd", ["baseline.hidden=[32]"]),
        ("dceo", ["baseline.laplacian.hidden=[32]", "baseline.laplacian.batch_size=32"]),
        ("frontier_planned", []),  # the planned agent's model and rewards, the frontier on it
        ("latent", ["baseline.latent.calibrate=50"]),  # the cells' sample and their model
    ],
)
def test_interrupted_and_resumed_task_equals_an_uninterrupted_run(
    run_lash, tmp_path, method, extra
):
    """Killed after a checkpoint and resumed: the same curve, success and final evaluation as a
    run that was never stopped (replay, optimizer, RNG and the episode in progress restored)."""
    import signal

    args = ["baseline", f"baseline={method}", *TINY_TASK, *extra, "budget=6000"]
    out = run_lash(*args, "hydra.run.dir=whole")
    assert out.returncode == 0, out.stderr
    proc = _start(tmp_path, *args, "hydra.run.dir=cut")
    _wait_for(tmp_path / "cut" / "checkpoint.safetensors")
    proc.send_signal(signal.SIGINT)
    proc.communicate(timeout=180)
    cut = json.loads((tmp_path / "cut" / "metrics.json").read_text())
    assert cut["status"] == "interrupted" and cut["env_steps"] < 6000
    # the run's clock goes on from the checkpoint: an hour spent before it is counted
    ckpt = tmp_path / "cut" / CHECKPOINT
    state = read_checkpoint(ckpt)
    write_checkpoint(ckpt, {**state, "elapsed": state["elapsed"] + 3600.0})
    out = run_lash(*args, "resume=true", "hydra.run.dir=cut")
    assert out.returncode == 0, out.stderr
    assert "resumed" in out.stdout

    def result(name):
        m = json.loads((tmp_path / name / "metrics.json").read_text())
        return {k: v for k, v in m.items() if k not in ("train_seconds", "wall_seconds", "sps")}

    assert result("cut") == result("whole")
    resumed = json.loads((tmp_path / "cut" / "metrics.json").read_text())
    assert resumed["wall_seconds"] >= resumed["train_seconds"] > 3600.0
    assert resumed["sps"] < 6000 / 3600.0


def test_a_damaged_checkpoint_is_refused_with_one_line(run_lash, tmp_path):
    args = ["baseline", *TINY_TASK, "budget=1000"]
    assert run_lash(*args, "hydra.run.dir=r").returncode == 0
    ckpt = tmp_path / "r" / "checkpoint.safetensors"
    ckpt.write_bytes(ckpt.read_bytes()[: len(ckpt.read_bytes()) // 2])  # a kill mid-copy
    before = (tmp_path / "r" / "metrics.json").read_text()
    out = run_lash(*args, "resume=true", "hydra.run.dir=r")
    assert out.returncode == 2
    assert (tmp_path / "r" / "metrics.json").read_text() == before  # nothing overwritten
    assert out.stderr.strip().startswith("lash baseline: resume=true:")
    assert "checkpoint.safetensors is unreadable" in out.stderr


def test_a_signal_while_the_figures_are_written_marks_the_run_interrupted(tmp_path, monkeypatch):
    """The budget is spent and evaluated but the figures are not all written: metrics.json says
    interrupted (resume=true redoes them from the last checkpoint), never "running"."""
    import lash_cli.tasks
    from lash_cli.cli import main

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(lash_cli.tasks, "write_figures", interrupted)
    monkeypatch.chdir(tmp_path)
    assert main(["baseline", *TINY_TASK, "hydra.run.dir=run"]) == 130
    m = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert m["status"] == "interrupted" and m["error"] == "interrupted in figures"
    assert m["env_steps"] == 400 and m["final_success_rate"] is not None
