"""Do torch's CPU kernels round the same on another kind of CPU? Emulated on this one.

torch, MKL and oneDNN pick their vector kernels by the processor (AVX-512, AVX2, ...; MKL also
by vendor). This script runs the ops lash's networks use in child processes under settings that
force other kernels on this machine, as a CPU without AVX-512 or another vendor would pick them,
and says which ops' results differ from the machine's own choice in any bit. With ``--run`` it
also runs a lash command under each setting and compares its metrics.json (wall-clock fields
and processor name aside) and the checkpoint's tensors, to see whether the differences reach
a run's numbers.

    python benchmarks/cpu_kernels.py
    python benchmarks/cpu_kernels.py --run "baseline experiment=keycorridor_s3r3 baseline=dqn"
    python benchmarks/cpu_kernels.py --only ATEN_CPU_CAPABILITY=default  # one setting beside
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shlex
import subprocess
import sys
import tempfile
from pathlib import Path

from safetensors.numpy import load_file

OWN = "this CPU's choice"
SETTINGS: dict[str, dict[str, str]] = {
    OWN: {},
    "ATEN_CPU_CAPABILITY=avx2": {"ATEN_CPU_CAPABILITY": "avx2"},
    "ATEN_CPU_CAPABILITY=default": {"ATEN_CPU_CAPABILITY": "default"},
    "MKL_CBWR=COMPATIBLE": {"MKL_CBWR": "COMPATIBLE"},
    "ONEDNN_MAX_CPU_ISA=SSE41": {"ONEDNN_MAX_CPU_ISA": "SSE41"},
}
UNCOMPARED = ("cpu", "sps")  # the processor's name and the speed, not the numbers

SHOWN = ("capability", "first_success_step", "final_success_rate")

OPS = """
import hashlib, json, torch
torch.manual_seed(0); torch.set_num_threads(1)
a, b = torch.randn(64, 333), torch.randn(333, 257)
x, w = torch.randn(32, 8, 16, 16), torch.randn(16, 8, 3, 3)
net = torch.nn.Sequential(torch.nn.Linear(333, 64), torch.nn.ReLU(), torch.nn.Linear(64, 4))
opt = torch.optim.Adam(net.parameters(), lr=1e-3)
for _ in range(20):
    opt.zero_grad(); torch.nn.functional.smooth_l1_loss(net(a), torch.ones(64, 4)).backward()
    opt.step()
out = {
    "linear (matmul)": a @ b,
    "conv2d": torch.nn.functional.conv2d(x, w),
    "sum": a.sum(1),
    "softmax": torch.softmax(a, 1),
    "exp, log": torch.log1p(torch.exp(a)),
    "20 Adam steps of an MLP": torch.cat([p.flatten() for p in net.parameters()]),
}
digest = {k: hashlib.sha256(v.detach().numpy().tobytes()).hexdigest() for k, v in out.items()}
print(json.dumps({"capability": torch.backends.cpu.get_cpu_capability(), **digest}))
"""


def child_env(extra: dict[str, str]) -> dict[str, str]:
    forced = {key for setting in SETTINGS.values() for key in setting}
    return {**{k: v for k, v in os.environ.items() if k not in forced}, **extra}


def ops_under(extra: dict[str, str]) -> dict[str, str]:
    args = [sys.executable, "-c", OPS]
    out = subprocess.run(args, env=child_env(extra), capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def run_under(extra: dict[str, str], command: str, folder: Path) -> dict[str, str]:
    args = ["lash", *shlex.split(command), "progress=false", f"hydra.run.dir={folder}"]
    subprocess.run(args, env=child_env(extra), capture_output=True, check=True)
    metrics = json.loads((folder / "metrics.json").read_text())
    kept = {k: v for k, v in metrics.items() if k not in UNCOMPARED and not k.endswith("seconds")}
    found = {"metrics.json": hashlib.sha256(json.dumps(kept, sort_keys=True).encode()).hexdigest()}
    for path in sorted(folder.rglob("*.safetensors")):
        digest = hashlib.sha256()
        for name, array in sorted(load_file(str(path)).items()):
            digest.update(name.encode() + array.tobytes())
        found[f"{path.relative_to(folder)} (tensors)"] = digest.hexdigest()
    for key in ("first_success_step", "final_success_rate"):
        found[key] = str(metrics.get(key))
    return found


def compare(results: dict[str, dict[str, str]]) -> None:
    base = results[OWN]
    width = max(len(k) for k in base)
    print(f"{'':{width}}  " + "  ".join(results))
    for key, value in base.items():
        cells = []
        for name, got in results.items():
            shown = got[key] if key in SHOWN else None
            cells.append(f"{shown or ('same' if got[key] == value else 'DIFFERS'):<{len(name)}}")
        print(f"{key:{width}}  " + "  ".join(cells))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--run", help="a lash command (without 'lash') to run under every setting")
    p.add_argument("--only", nargs="+", choices=list(SETTINGS)[1:], help="these settings only")
    args = p.parse_args()
    settings = {k: v for k, v in SETTINGS.items() if k == OWN or k in (args.only or SETTINGS)}
    compare({name: ops_under(extra) for name, extra in settings.items()})
    if args.run:
        with tempfile.TemporaryDirectory() as tmp:
            runs = {
                name: run_under(extra, args.run, Path(tmp) / str(i))
                for i, (name, extra) in enumerate(settings.items())
            }
        print()
        compare(runs)


if __name__ == "__main__":
    main()
