"""What a uniform random walk achieves on each preset: the share of seeds that succeed within
the preset's task budget, and when. These are the numbers in each preset's YAML header.

Runs `lash baseline baseline=random experiment=<preset> seed=<s>` for every seed through the
real executable and reads each run's metrics.json.

    python benchmarks/random_walk.py --presets keycorridor_s3r3 unlockpickup --seeds 20 \
        --out benchmarks/results/random_walk.json

An existing --out keeps its rows of the other presets; the presets run here replace theirs.
"""

from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

PRESETS = (
    "keycorridor_s3r3",
    "unlockpickup",
    "multiroom_n4s5",
    "obstructedmaze_1dl",
    "lavacrossing_s9n1",
    "doorkey16_grid",
)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--presets", nargs="+", default=list(PRESETS))
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--lash", default=str(Path(sys.executable).with_name("lash")))
    p.add_argument("--out", type=Path, default=None)
    args = p.parse_args(argv)
    kept = []
    if args.out and args.out.is_file():
        kept = [
            r for r in json.loads(args.out.read_text())["rows"] if r["preset"] not in args.presets
        ]
    rows = []
    root = Path(tempfile.mkdtemp(prefix="random_walk_"))
    try:
        for preset in args.presets:
            runs = []
            for seed in range(args.seeds):
                folder = root / f"{preset}_{seed}"
                cmd = [args.lash, "baseline", "baseline=random", f"experiment={preset}"]
                cmd += [f"seed={seed}", "progress=false", f"hydra.run.dir={folder}"]
                proc = subprocess.run(cmd, capture_output=True, text=True)
                if proc.returncode != 0:
                    sys.exit(f"{' '.join(cmd)} failed:\n{proc.stderr}")
                m = json.loads((folder / "metrics.json").read_text())
                runs.append(
                    {"seed": seed, "success": m["success"], "step": m["first_success_step"]}
                )
            steps = [r["step"] for r in runs if r["success"]]
            row = {
                "preset": preset,
                "budget": m["budget"],
                "seeds": args.seeds,
                "success_share": len(steps) / args.seeds,
                "median_first_success": float(np.median(steps)) if steps else None,
                "runs": runs,
            }
            rows.append(row)
            if args.out:  # after every preset: a crash keeps what was measured
                args.out.write_text(json.dumps({"rows": [*kept, *rows]}, indent=1) + "\n")
            median = "-" if not steps else f"{row['median_first_success']:,.0f}"
            print(
                f"{preset:22s} budget {row['budget']:>8,}: {len(steps)}/{args.seeds} seeds "
                f"succeed, median first success {median}",
                flush=True,
            )
    finally:
        shutil.rmtree(root, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
