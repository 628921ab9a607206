"""One deep-path discover per device: how much a GPU speeds up a grid run.

Runs the same short `lash discover` (DoorKey-16's grid, the cnn torso, `explorer=latent`,
`skills.learner=timed`) once per `--devices` entry and writes each run's wall time and phase
times (explore, Laplacian, skills) to JSON, beside the per-step costs of
`benchmarks/torso_cost.py --devices ...`.

    python benchmarks/device_speed.py --devices cpu cuda --out benchmarks/results/device_speed.json
    python benchmarks/device_speed.py --devices cpu --levels 1   # the CPU half alone
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

RUN = [
    *("discover", "experiment=doorkey16_grid", "explorer=latent", "skills.learner=timed"),
    *("explore_steps=10000", "skills.steps=10000", "progress=false"),
]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--devices", nargs="+", default=["cpu", "cuda"])
    p.add_argument("--levels", type=int, default=2)
    p.add_argument("--root", type=Path, default=Path("outputs/device_speed"))
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    lash = str(Path(sys.executable).with_name("lash"))
    rows = []
    for name in args.devices:
        folder = args.root / name.replace(":", "_")
        shutil.rmtree(folder, ignore_errors=True)
        cmd = [lash, *RUN, f"levels={args.levels}", f"device={name}", f"hydra.run.dir={folder}"]
        start = time.perf_counter()
        out = subprocess.run(cmd, capture_output=True, text=True)
        wall = time.perf_counter() - start
        if out.returncode != 0:
            print(out.stderr[-2000:], file=sys.stderr)
            return out.returncode
        metrics = json.loads((folder / "metrics.json").read_text())
        phases = [level["seconds"] for level in metrics["levels"]]
        rows.append({"device": metrics["device"], "wall_seconds": wall, "seconds": phases})
        print(f"{metrics['device']:8s} {wall:7.1f} s  phases per level {phases}", flush=True)
    if args.out:
        args.out.write_text(
            json.dumps({"command": RUN, "levels": args.levels, "runs": rows}, indent=1)
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
