"""Developer sessions: `nox -s tests`, `nox -s lint`, `nox -s typecheck`, `nox -s bench`.

Each session installs the project into its own virtual environment with the CPU build of torch
that this project pins (an unpinned torch would pull a multi-GB CUDA build)."""

import nox

nox.options.sessions = ["lint", "typecheck", "tests"]
nox.options.reuse_existing_virtualenvs = True

TORCH = "torch==2.13.0"


@nox.session
def tests(session: nox.Session) -> None:
    """The default test suite on two workers (fast; long experiments live in benchmarks/), with
    the SLURM and Ray launcher plugins so their configs are composed for real; the slowest
    tests are listed at the end, to keep the suite's time in view."""
    session.install(TORCH)
    session.install("-e", ".[dev,slurm,ray]")
    args = session.posargs or ["-n", "2", "--durations=15"]
    session.run("pytest", *args, env={"OPENBLAS_NUM_THREADS": "1"})


@nox.session
def lint(session: nox.Session) -> None:
    """ruff check, ruff format --check, and the import contract of pyproject.toml (layers that
    data flows through one way, no import circle)."""
    session.install("ruff>=0.6", "import-linter>=2.1")
    session.run("ruff", "check", "src", "tests", "benchmarks", "noxfile.py", "setup.py")
    session.run("ruff", "format", "--check", "src", "tests", "benchmarks", "noxfile.py", "setup.py")
    session.run("lint-imports", env={"PYTHONPATH": "src"})


@nox.session
def typecheck(session: nox.Session) -> None:
    """mypy over the package."""
    session.install(TORCH)
    session.install("-e", ".[dev]")
    session.run("mypy")


@nox.session
def bench(session: nox.Session) -> None:
    """The performance benchmarks (about 15 minutes on 2 idle cores): each prints its table and
    writes JSON to benchmarks/results/. `nox -s bench -- throughput` runs one of them."""
    session.install(TORCH)
    session.install("-e", ".[bench]")
    runs = {
        "bad_input": ["benchmarks/bad_input.py"],
        "throughput": ["benchmarks/throughput.py"],
        "sb3_dqn": ["benchmarks/sb3_dqn.py"],
        "discover_cost": ["benchmarks/run_cost.py", "discover", "env=fourrooms", "levels=3"],
        "laplacian_quality": ["benchmarks/laplacian_quality.py"],
    }
    unknown = set(session.posargs) - set(runs)
    if unknown:
        session.error(f"unknown benchmark {sorted(unknown)}: choose from {', '.join(runs)}")
    for name in session.posargs or runs:
        session.run("python", *runs[name], env={"OPENBLAS_NUM_THREADS": "1"})
