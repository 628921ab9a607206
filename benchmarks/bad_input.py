"""Wall time until `lash` refuses bad input, through the real CLI (a fresh process per try).

Prints one row per case (best and median of ``--tries``) and writes JSON beside the other
benchmark results. The target is under one second per case.

    python benchmarks/bad_input.py [--tries 5] [--out benchmarks/results/bad_input.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CASES = [
    ("discover", "levels=0"),
    ("discover", "option_length=0"),
    ("discover", "laplacian.d=1"),
    ("discover", "agent.gamma=1.5"),
    ("discover", "agent.lr=abc"),
    ("discover", "explorer=greedy", "explorer.epsilon=2"),
    ("discover", "env=doorkey", "env.size=3"),
    ("discover", "foo=1"),
    ("solve", "budget=-5"),
    ("solve", "train.eval_epsilon=2"),
    ("baseline", "baseline=rnd", "baseline.lr=-1"),
    ("baseline", "baseline=dceo", "baseline.termination=0"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tries", type=int, default=5)
    parser.add_argument("--out", default="benchmarks/results/bad_input.json")
    args = parser.parse_args()
    lash = str(Path(sys.executable).with_name("lash"))
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in CASES:
            times, last = [], None
            for _ in range(args.tries):
                t0 = time.perf_counter()
                last = subprocess.run(
                    [lash, *case, f"hydra.run.dir={tmp}/run"], capture_output=True, text=True
                )
                times.append(time.perf_counter() - t0)
            assert last is not None
            rows.append(
                {
                    "command": " ".join(case),
                    "exit": last.returncode,
                    "best_s": min(times),
                    "median_s": statistics.median(times),
                    "message": last.stderr.strip(),
                }
            )
    width = max(len(r["command"]) for r in rows)
    print(f"{'lash ...':<{width}}  exit  best s  median s")
    for r in rows:
        print(f"{r['command']:<{width}}  {r['exit']:>4}  {r['best_s']:6.2f}  {r['median_s']:8.2f}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(rows, indent=2) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
