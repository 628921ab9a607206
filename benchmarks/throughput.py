"""Throughput, where the time goes, and peak memory of every `lash` command.

Each command runs twice through the real CLI, each time in its own process: once plain, for env
steps/s (metrics.json) and peak RSS (the child's own rusage), and once under cProfile, for the
share of the run's main function spent in each part: env stepping (`LashEnv.step/reset`),
learning (gradient steps of the DQN core, the Laplacian learner, RND, the planner and its fit),
acting (Q forward passes and skill lookups of node execution), replay (add/sample/priorities),
report (final evaluation, skill stats, figures) and the rest (Python loop, logging,
checkpoints). cProfile slows Python code more than torch kernels, so the
env and "rest" shares are upper bounds. Discover's phases are timed from its metrics.json.

    python benchmarks/throughput.py                   # DoorKey-16, 100-step episodes, 20k budget
    python benchmarks/throughput.py --budget 100000 --commands dqn rnd
    python benchmarks/throughput.py --lash ../old/.venv/bin/lash .venv/bin/lash --no-profile

With several ``--lash`` executables (say, the previous commit's install and this one) every
command runs with each in turn, side by side on the same machine, and the table has a row each.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import pstats
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

PARTS: dict[str, list[tuple[str, str]]] = {
    "env": [("envs/minigrid_env.py", "step"), ("envs/minigrid_env.py", "reset")],
    "learning": [
        ("agents/learner.py", "update"),
        ("laplacian/trainer.py", "step"),
        ("agents/rnd.py", "rewards"),
        ("agents/rnd.py", "observe"),
        ("skills/planner.py", "plan"),
        ("skills/planner.py", "fit_network"),
    ],
    "acting": [
        ("agents/learner.py", "q_values"),
        ("skills/dag.py", "greedy_action"),
    ],
    "report": [  # final evaluation, skill stats, figures and CSVs
        ("lash_cli/tasks.py", "evaluate_policy"),
        ("lash_cli/tasks.py", "write_figures"),
        ("skills/stats.py", "skill_stats"),
        ("lash_cli/discovery.py", "eigenvectors_csv"),
    ],
    "replay": [
        ("buffers.py", "add"),
        ("buffers.py", "sample"),
        ("buffers.py", "update_priorities"),
        ("buffers.py", "add_episode"),
    ],
}
MAIN = {
    "discover": ("lash_cli/discovery.py", "discover"),
    "task": ("lash_cli/tasks.py", "run_task"),
}


def lash_args(name: str, preset: list[str], budget: int, dag: Path | None) -> list[str]:
    if name == "discover":
        return ["discover", *preset, "levels=3"]
    if name == "solve":
        return ["solve", *preset, f"budget={budget}", f"dag={dag}"]
    return ["baseline", *preset, f"baseline={name}", f"budget={budget}"]


def run(
    lash: str, args: list[str], folder: Path, profile: Path | None = None
) -> tuple[float, float, float]:
    """Runs ``lash ARGS`` into ``folder``; returns wall seconds, peak RSS MiB and CPU seconds
    (user + system) of that child. On a shared machine the CPU time varies far less than the
    wall time."""
    prefix = [sys.executable, "-m", "cProfile", "-o", str(profile)] if profile else []
    cmd = [*prefix, lash, *args, "progress=false", f"hydra.run.dir={folder}"]
    t0 = time.time()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read() if proc.stderr else ""
    if proc.returncode != 0:
        sys.exit(f"{lash} {' '.join(args)} failed:\n{err}")
    return time.time() - t0, usage.ru_maxrss / 1024, usage.ru_utime + usage.ru_stime


def shares(profile: Path, command: str) -> dict[str, float]:
    """Share of the main loop's time in each part. A leaf's time counts only for calls from
    outside the leaves, so a Laplacian step's own sampling is not counted twice."""
    stats = pstats.Stats(str(profile)).stats  # type: ignore[attr-defined]

    def name(key: tuple[str, int, str]) -> tuple[str, str]:
        return key[0].replace(os.sep, "/"), key[2]

    part_of = {}
    for key in stats:
        file, func = name(key)
        for part, leaves in PARTS.items():
            if any(file.endswith(lf) and func == lfn for lf, lfn in leaves):
                part_of[key] = part
    main_file, main_func = MAIN["discover" if command == "discover" else "task"]
    total = sum(
        v[3] for k, v in stats.items() if name(k)[0].endswith(main_file) and k[2] == main_func
    )
    out = dict.fromkeys(PARTS, 0.0)
    for key, part in part_of.items():
        callers = stats[key][4]
        out[part] += sum(c[3] for caller, c in callers.items() if caller not in part_of)
    out = {k: v / total if total else 0.0 for k, v in out.items()}
    out["rest"] = max(0.0, 1.0 - sum(out.values()))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--preset", nargs="*", default=["experiment=doorkey16_short"])
    p.add_argument("--budget", type=int, default=20_000, help="task env steps of solve/baselines")
    p.add_argument(
        "--commands",
        nargs="*",
        default=["discover", "solve", "random", "dqn", "rnd", "dceo"],
        help="discover, solve (needs discover first), random, dqn, rnd, dceo",
    )
    p.add_argument(
        "--lash",
        nargs="*",
        default=[str(Path(sys.executable).with_name("lash"))],
        help="lash executables to compare, each command run with each in turn",
    )
    p.add_argument("--no-profile", action="store_true", help="only env steps/s and memory")
    p.add_argument("--repeat", type=int, default=1, help="runs of each; the table shows medians")
    p.add_argument(
        "--out", type=Path, default=Path(__file__).parent / "results" / "throughput.json"
    )
    args = p.parse_args()
    rows: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as tmp:
        runs = itertools.product(range(args.repeat), args.commands, enumerate(args.lash))
        for rep, name, (i, lash) in runs:
            root = Path(tmp) / f"{i}_{rep}"
            if name == "solve" and not (root / "discover" / "dag").is_dir():
                sys.exit("solve needs a DAG: list discover before solve in --commands")
            cli = lash_args(name, args.preset, args.budget, root / "discover" / "dag")
            wall, peak, cpu = run(lash, cli, root / name)
            metrics = json.loads((root / name / "metrics.json").read_text())
            if not args.no_profile:
                run(lash, cli, root / f"{name}_profiled", profile=root / f"{name}.prof")
            row: dict[str, Any] = {
                "command": name,
                "lash": lash,
                "repeat": rep,
                "args": cli,
                "wall_seconds": wall,
                "cpu_seconds": cpu,
                "peak_rss_mib": peak,
                "env_steps": metrics.get("env_steps"),
                "shares": {} if args.no_profile else shares(root / f"{name}.prof", name),
            }
            if name == "discover":
                phases: dict[str, float] = {}
                for lv in metrics["levels"]:
                    for k in ("explore", "laplacian", "skills"):
                        phases[k] = phases.get(k, 0.0) + lv["seconds"][k]
                row["phase_seconds"] = phases
                row["sps"] = metrics["env_steps"] / max(1e-9, phases["explore"] + phases["skills"])
            else:
                row["sps"] = metrics["sps"]
            rows.append(row)
            print(
                f"{name} ({lash}): {row['sps']:.0f} env steps/s, {wall:.1f} s, {peak:.0f} MiB",
                flush=True,
            )

    table = Table(title=f"{' '.join(args.preset)}; tasks {args.budget:,} env steps; medians")
    several = len(args.lash) > 1
    parts = [] if args.no_profile else [*PARTS, "rest"]
    cols = ["command", *(["lash"] if several else []), "env steps/s", "wall", "CPU", "peak RSS"]
    cols += parts
    for col in cols:
        table.add_column(col, justify="right")
    for name, lash in itertools.product(args.commands, args.lash):
        same = [r for r in rows if r["command"] == name and r["lash"] == lash]
        r = same[0]
        keys = ("sps", "wall_seconds", "cpu_seconds")
        median = {k: float(np.median([x[k] for x in same])) for k in keys}
        table.add_row(
            name,
            *([lash] if several else []),
            f"{median['sps']:,.0f}" + (f" ({len(same)} runs)" if len(same) > 1 else ""),
            f"{median['wall_seconds']:.1f} s",
            f"{median['cpu_seconds']:.1f} s",
            f"{max(x['peak_rss_mib'] for x in same):.0f} MiB",
            *(f"{100 * r['shares'][k]:.0f} %" for k in parts),
        )
    Console().print(table)
    for r in rows:
        if "phase_seconds" in r and r["repeat"] == 0:
            ph = r["phase_seconds"]
            print(
                "discover phases (all levels): "
                + ", ".join(f"{k} {v:.1f} s" for k, v in ph.items())
            )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(
        json.dumps({"preset": args.preset, "budget": args.budget, "runs": rows}, indent=2)
    )
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
