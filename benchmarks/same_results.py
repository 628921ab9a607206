"""Do two installs of lash give the same results? For checking that a refactor changed nothing.

Runs the same commands with two `lash` executables (say, a checkout of the previous commit in
its own virtual environment, and this one) and compares what they wrote: metrics.json without
wall-clock fields, and for discover runs every weight and plan file of the DAG (sha256) and the
eigenvector CSVs. Solve runs of both use the DAG the first executable discovered, so a solve row
checks the task code alone.

    python benchmarks/same_results.py --old ../old-venv/bin/lash --new .venv/bin/lash
    python benchmarks/same_results.py --old A --new B --only baseline_dqn baseline_rnd
    python benchmarks/same_results.py --old A --new B --allow-added  # new metrics fields
    python benchmarks/same_results.py --metrics OLD.json NEW.json ...  # written runs, pair by pair
"""

from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

DOORKEY8_DAG = "discover_doorkey8"
COMMANDS: dict[str, list[str]] = {
    "discover_fourrooms": ["discover", "env=fourrooms", "levels=2"],
    "discover_doorkey16_short": ["discover", "experiment=doorkey16_short", "levels=2"],
    DOORKEY8_DAG: [
        *("discover", "experiment=doorkey8", "levels=2"),
        *("explore_steps=5000", "skills.steps=5000"),
    ],
    "discover_doorkey8_dqn_skills": [
        *("discover", "experiment=doorkey8", "levels=2", "skills.learner=dqn"),
        *("explore_steps=5000", "skills.steps=5000"),
    ],
    "discover_doorkey16_grid_deep": [
        *("discover", "experiment=doorkey16_grid", "levels=2"),
        *("explorer=latent", "skills.learner=timed", "explore_steps=3000", "skills.steps=3000"),
    ],
    "solve_doorkey8": ["solve", "experiment=doorkey8", "budget=5000"],
    "solve_doorkey8_random_walk": [
        *("solve", "experiment=doorkey8", "budget=5000", "solve.mode=random_walk"),
    ],
    **{
        f"baseline_{name}": ["baseline", "experiment=doorkey8", f"baseline={name}", "budget=5000"]
        for name in ("dqn", "rnd", "dceo", "random")
    },
}
TIMES = {"wall_seconds", "train_seconds", "sps", "seconds", "seconds_per_step", "dag"}


def without_times(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: without_times(v) for k, v in x.items() if k not in TIMES}
    if isinstance(x, list):
        return [without_times(v) for v in x]
    return x


def files(folder: Path) -> dict[str, str]:
    """sha256 of every DAG weight/plan file and eigenvector CSV under a run folder."""
    out = {}
    for path in sorted(folder.rglob("*")):
        if path.suffix == ".safetensors" and path.parent.name == "dag" or path.suffix == ".csv":
            out[str(path.relative_to(folder))] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out


def first_difference(a: Any, b: Any, where: str = "", added: bool = False) -> str | None:
    """Where two JSON values first differ; ``added``: a key only the new side has is fine
    (a new field of metrics.json, not a changed result)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b), key=str):
            if added and k not in a:
                continue
            if k not in a or k not in b:
                return f"{where}.{k}: only in {'new' if k in b else 'old'}"
            found = first_difference(a[k], b[k], f"{where}.{k}", added)
            if found:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return f"{where}: {len(a)} vs {len(b)} entries"
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            found = first_difference(x, y, f"{where}[{i}]", added)
            if found:
                return found
        return None
    return None if a == b else f"{where}: {a!r} vs {b!r}"


def run(lash: str, args: list[str], folder: Path) -> float:
    done = folder / "metrics.json"
    if done.is_file() and json.loads(done.read_text()).get("status") == "complete":
        return 0.0  # kept from an earlier call with the same --out
    cmd = [lash, *args, "progress=false", f"hydra.run.dir={folder}"]
    t0 = time.time()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{proc.stderr}")
    return time.time() - t0


def compare_metrics(paths: list[Path]) -> None:
    """Runs already written (say, a DAG made again for a later table): each pair of metrics.json,
    old then new, compared without wall-clock fields."""
    if len(paths) % 2:
        sys.exit(f"--metrics takes pairs OLD NEW; got {len(paths)} files")
    same = True
    for old, new in zip(paths[::2], paths[1::2], strict=True):
        a, b = (without_times(json.loads(path.read_text())) for path in (old, new))
        diff = first_difference(a, b, "metrics")
        same = same and diff is None
        print(f"{new}: {'identical' if diff is None else f'DIFFERENT at {diff}'} to {old}")
    sys.exit(0 if same else 1)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--metrics", nargs="+", type=Path, help="compare written metrics.json pairs")
    p.add_argument("--old", help="the reference lash executable")
    p.add_argument("--new", help="the lash executable to check")
    p.add_argument("--out", type=Path, default=Path("outputs/same_results"))
    p.add_argument("--only", nargs="*", choices=sorted(COMMANDS), help="a subset of the runs")
    p.add_argument("--fresh-new", action="store_true", help="rerun the new side even if done")
    p.add_argument(
        "--allow-added", action="store_true", help="metrics keys only the new side writes are fine"
    )
    args = p.parse_args()
    if args.metrics:
        compare_metrics(args.metrics)
    if not (args.old and args.new):
        p.error("--old and --new are both needed (or --metrics OLD NEW ...)")
    names = args.only or list(COMMANDS)
    if any(n.startswith("solve") for n in names) and DOORKEY8_DAG not in names:
        names.insert(0, DOORKEY8_DAG)
    dag = (args.out / "old" / DOORKEY8_DAG / "dag").absolute()
    results = []
    for name in names:
        cmd = COMMANDS[name] + ([f"dag={dag}"] if name.startswith("solve") else [])
        new_folder = args.out / "new" / name
        if args.fresh_new and new_folder.exists():
            import shutil

            shutil.rmtree(new_folder)
        t_old = run(args.old, cmd, args.out / "old" / name)
        t_new = run(args.new, cmd, new_folder)
        a = json.loads((args.out / "old" / name / "metrics.json").read_text())
        b = json.loads((new_folder / "metrics.json").read_text())
        diff = first_difference(without_times(a), without_times(b), "metrics", args.allow_added)
        if diff is None and cmd[0] == "discover":
            diff = first_difference(files(args.out / "old" / name), files(new_folder), "files")
        results.append({"run": name, "args": cmd, "identical": diff is None, "difference": diff})
        verdict = "identical" if diff is None else f"DIFFERENT at {diff}"
        print(f"{name}: {verdict} (old {t_old:.0f} s, new {t_new:.0f} s)", flush=True)
    (args.out / "same_results.json").write_text(json.dumps(results, indent=2) + "\n")
    sys.exit(0 if all(r["identical"] for r in results) else 1)


if __name__ == "__main__":
    main()
