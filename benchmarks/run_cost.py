"""Wall time and peak memory of one `lash` run: `python benchmarks/run_cost.py COMMAND [overrides]`.

Runs the real CLI in a subprocess, so the numbers are what a user sees; peak RSS is the child's
maximum resident set size. For discover it also prints the per-level phase times, for solve and
baseline the env steps per second, from the run's metrics.json. The run folder is temporary
unless ``hydra.run.dir=...`` is among the overrides. Writes
benchmarks/results/cost_<command>_<preset or env><size>[_<baseline>].json.

    python benchmarks/run_cost.py discover env=fourrooms levels=3
    python benchmarks/run_cost.py baseline experiment=doorkey16_short baseline=dceo
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    if len(sys.argv) < 2 or sys.argv[1] not in ("discover", "solve", "baseline"):
        sys.exit("usage: run_cost.py discover|solve|baseline [overrides...]")
    command, overrides = sys.argv[1], sys.argv[2:]
    lash = str(Path(sys.executable).with_name("lash"))
    kept = [o.partition("=")[2] for o in overrides if o.startswith("hydra.run.dir=")]
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(kept[-1]) if kept else Path(tmp) / "run"  # pass hydra.run.dir= to keep it
        t0 = time.time()
        proc = subprocess.run(
            [lash, command, f"hydra.run.dir={run}", *overrides, "progress=false"],
            capture_output=True,
            text=True,
        )
        wall = time.time() - t0
        peak_mib = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
        if proc.returncode != 0:
            sys.exit(proc.stderr)
        metrics = json.loads((run / "metrics.json").read_text())
    print(f"lash {command} {' '.join(overrides)}")
    steps = metrics.get("env_steps", metrics.get("budget"))
    print(f"wall {wall:.1f} s   peak RSS {peak_mib:.0f} MiB   env steps {steps}")
    record = {
        "command": command,
        "overrides": overrides,
        "wall_seconds": wall,
        "peak_rss_mib": peak_mib,
    }
    if command == "discover":
        for lv in metrics["levels"]:
            s = lv["seconds"]
            print(
                f"  level {lv['level']}: explore {s['explore']:.1f} s,"
                f" laplacian {s['laplacian']:.1f} s, skills {s['skills']:.1f} s,"
                f" overlap_4 {lv['laplacian'].get('overlap_4', 0):.3f}"
            )
        record["levels"] = [lv["seconds"] for lv in metrics["levels"]]
    else:
        print(f"  {metrics['method']}: {metrics['sps']:.0f} env steps/s")
        record["sps"] = metrics["sps"]
    env = metrics["env"]
    record["ground_truth"] = metrics.get("ground_truth")
    presets = [o.partition("=")[2] for o in overrides if o.startswith("experiment=")]
    world = env.get("id") or f"{env['name']}{env['size']}"
    name = f"cost_{command}_{presets[-1] if presets else world}"
    if command == "baseline":
        name += f"_{metrics['method']}"
    out = Path(f"benchmarks/results/{name}.json")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(record, indent=2) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
