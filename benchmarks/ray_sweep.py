"""One sweep of the task table through a local Ray cluster, against the same sweep run locally.

Starts a Ray head on this machine (`ray start --head`), runs the sweep with
`hydra/launcher=ray_cluster` (hydra-ray-launcher, `pip install -e '.[ray]'`), runs it again with
Hydra's basic launcher (one job after another in this process's machine), and checks that every
job's metrics.json is the same either way (wall-clock fields aside): a distributed engine
exercised for real, with the results it must give. Then `lash evaluate` on the Ray runs.

    python benchmarks/ray_sweep.py          # random and frontier, seeds 0-3, doorkey16_short
    python benchmarks/ray_sweep.py --sweep baseline=dqn seed=0,1 --cpus 2
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from same_results import first_difference, without_times  # noqa: E402

SWEEP = ["baseline=random,frontier", "seed=0,1,2,3", "experiment=doorkey16_short"]


def multirun(lash: str, command: str, sweep: list[str], folder: Path, launcher: list[str]) -> float:
    cmd = [lash, command, "-m", *sweep, "progress=false", f"hydra.sweep.dir={folder}", *launcher]
    t0 = time.time()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed:\n{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
    return time.time() - t0


def metrics(folder: Path) -> dict[str, dict]:
    return {
        p.parent.name: without_times(json.loads(p.read_text()))
        for p in sorted(folder.glob("*/metrics.json"))
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--lash", default="lash")
    p.add_argument("--ray", default="ray", help="the ray CLI of the same environment")
    p.add_argument("--command", default="baseline")
    p.add_argument("--sweep", nargs="*", default=SWEEP)
    p.add_argument("--cpus", type=int, default=2, help="CPUs of the local Ray head")
    p.add_argument("--root", type=Path, help="where the runs go (default: a temporary folder)")
    p.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "ray_sweep.json")
    args = p.parse_args()
    root = args.root or Path(tempfile.mkdtemp(prefix="lash_ray_"))
    head = [args.ray, "start", "--head", f"--num-cpus={args.cpus}", "--include-dashboard=false"]
    subprocess.run(head, check=True, capture_output=True)
    try:
        ray_s = multirun(
            args.lash, args.command, args.sweep, root / "ray", ["hydra/launcher=ray_cluster"]
        )
    finally:
        subprocess.run([args.ray, "stop"], capture_output=True)
    local_s = multirun(args.lash, args.command, args.sweep, root / "local", [])
    on_ray, local = metrics(root / "ray"), metrics(root / "local")
    differences = {
        job: first_difference(local.get(job), m) for job, m in on_ray.items() if local.get(job) != m
    }
    evaluate = [
        args.lash,
        "evaluate",
        f"runs={root / 'ray'}",
        "figures=false",
        f"hydra.run.dir={root / 'evaluate'}",
    ]
    subprocess.run(evaluate, check=True, capture_output=True)
    table = json.loads((root / "evaluate" / "results.json").read_text())["rows"]
    result = {
        "command": args.command,
        "sweep": args.sweep,
        "cpus": args.cpus,
        "jobs": len(on_ray),
        "jobs_local": len(local),
        "identical": not differences and len(on_ray) == len(local) > 0,
        "differences": differences,
        "wall_seconds": {"ray": round(ray_s, 1), "local": round(local_s, 1)},
        "rows": [
            {k: r[k] for k in ("env", "method", "runs", "successes", "steps_median")} for r in table
        ],
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps({k: v for k, v in result.items() if k != "rows"}, indent=2))
    for r in result["rows"]:
        print(r)
    sys.exit(0 if result["identical"] else 1)


if __name__ == "__main__":
    main()
