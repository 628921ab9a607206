"""`lash SUBCOMMAND [hydra overrides]`: pick the subcommand's Hydra app and hand it the rest.

The subcommand is removed from ``sys.argv`` before the app runs, so Hydra's own flags (``-m``,
``--cfg``, ``--help``, ``hydra.run.dir=...``, launchers, ``-sc`` shell completion) work unchanged.
Config-group choices (``env=...``) are checked against conf/ first, so a typo is a one-line
error instead of Hydra's multi-line report."""

from __future__ import annotations

import importlib
import os
import re
import sys
from collections.abc import Sequence

# numpy's BLAS threads contend with torch's and slowed training steps 10x when both ran
# multi-threaded in one process: keep BLAS single-threaded unless the user says otherwise.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from lash_cli import __version__  # noqa: E402
from lash_cli.commands import COMMANDS, config_dir  # noqa: E402

USAGE = """usage: lash COMMAND [OVERRIDES...] [HYDRA FLAGS]

Reward-free skill discovery with Laplacian Skill Hierarchies (LaSH) on MiniGrid.

commands:
{commands}

Overrides are Hydra's: key=value, group=option, -m for sweeps, --cfg job to print the config.
`lash COMMAND --help` lists a command's config groups and options.
Shell completion: eval "$(lash -sc install=bash)"
"""


def _usage() -> str:
    width = max(len(c) for c in COMMANDS)
    lines = "\n".join(f"  {name:<{width}}  {summary}" for name, (_, summary) in COMMANDS.items())
    return USAGE.format(commands=lines)


def group_choice_error(overrides: Sequence[str]) -> str | None:
    """A one-line error for an override that picks a config-group option that does not exist."""
    root = config_dir()
    for item in overrides:
        if item.startswith("-") or "=" not in item:
            continue
        key, _, value = item.partition("=")
        key = key.lstrip("+~")
        group = root / key
        if not group.is_dir() or key.startswith("hydra"):
            continue
        options = sorted(p.stem for p in group.glob("*.yaml"))
        for choice in value.split(","):
            choice = choice.strip()
            if choice and choice not in options:
                return f"{key}={choice} is unknown: allowed {key} values are {', '.join(options)}"
    return None


def preset_command_error(command: str, overrides: Sequence[str]) -> str | None:
    """A one-line error for a discover-only preset (one that sets the skill learner or the
    explorer, keys solve and baseline do not have) given to another command; the preset names
    its task preset in a ``# discover preset; tasks: <name>`` line."""
    if command == "discover":
        return None
    for item in overrides:
        key, _, value = item.lstrip("+~").partition("=")
        path = config_dir() / "experiment" / f"{value}.yaml"
        if key != "experiment" or not path.is_file():
            continue
        found = re.search(r"^# discover preset; tasks: (\S+)", path.read_text(), re.M)
        if found:
            dag = f" with dag=<a {value} DAG>" if command == "solve" else ""
            return (
                f"experiment={value} is a discover preset; {command} takes "
                f"experiment={found[1]} (the same MDP and task){dag}"
            )
    return None


def output_dir_error(overrides: Sequence[str]) -> str | None:
    """A one-line error when the run folder cannot be created (read-only or missing mount),
    found by creating and removing a probe folder in its nearest existing ancestor."""
    import tempfile
    from pathlib import Path

    key = (
        "hydra.sweep.dir" if any(o in ("-m", "--multirun") for o in overrides) else "hydra.run.dir"
    )
    target = "outputs"
    for item in overrides:
        if item.startswith(key + "="):
            target = item.partition("=")[2]
    folder = Path(target.split("$", 1)[0] or ".").absolute()
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        Path(tempfile.mkdtemp(dir=folder, prefix=".lash-probe-")).rmdir()
    except OSError as e:
        return (
            f"cannot create the run folder {target}: {folder} is not writable ({e.strerror}); "
            f"pass {key}=<a writable folder>"
        )
    return None


def command_groups(command: str) -> list[str]:
    """The config groups in the defaults list of conf/<command>.yaml (hydra's excluded)."""
    import yaml

    defaults = yaml.safe_load((config_dir() / f"{command}.yaml").read_text()).get("defaults", [])
    names = [next(iter(d)) for d in defaults if isinstance(d, dict)]
    return [n.split("/")[0] for n in names if not n.startswith(("hydra", "override"))]


def unknown_key_error(command: str, overrides: Sequence[str]) -> str | None:
    """A one-line error for ``key=value`` where the composed config has no such key."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from omegaconf import OmegaConf

    pairs = [o.partition("=") for o in overrides if "=" in o and not o.startswith("-")]
    root = config_dir()
    own = command_groups(command)
    for k, _, _ in pairs:
        if (root / k).is_dir() and not k.startswith("hydra") and k not in own:
            return f"{k} is not a config group of lash {command}; its groups: {', '.join(own)}"
    groups = [f"{k}={v.split(',')[0]}" for k, _, v in pairs if (root / k).is_dir()]
    keys = [
        k for k, _, _ in pairs if not k.startswith(("+", "~", "hydra")) and not (root / k).is_dir()
    ]
    if not keys:
        return None
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(root), version_base="1.3"):
        cfg = compose(config_name=command, overrides=groups)
    GlobalHydra.instance().clear()
    missing = object()
    for key in keys:
        if OmegaConf.select(cfg, key, default=missing) is missing:
            parent, _, _ = key.rpartition(".")
            node = OmegaConf.select(cfg, parent) if parent else cfg
            known = ", ".join(str(k) for k in node) if OmegaConf.is_dict(node) else "none"
            where = f"under {parent}" if parent else "at the top level"
            return f"unknown key {key}; keys {where}: {known}"
    return None


def _complete_command(line: str) -> bool:
    """Handle ``-sc query=bash`` sent by the installed completion script for the whole line.

    Returns True if it printed command names itself (no command typed yet)."""
    words = line.split()
    typed_command = (
        len(words) >= 2 and words[1] in COMMANDS and (len(words) > 2 or line[-1:] == " ")
    )
    if typed_command:
        rest = line.split(None, 2)[2] if len(words) > 2 else ""
        os.environ["COMP_LINE"] = f"{words[0]} {rest}"
        os.environ["COMP_POINT"] = str(len(os.environ["COMP_LINE"]))
        return False
    prefix = words[1] if len(words) >= 2 else ""
    print(" ".join(c for c in COMMANDS if c.startswith(prefix)))
    return True


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    prog = sys.argv[0] if sys.argv else "lash"
    if not args or args[0] in ("-h", "--help", "help"):
        print(_usage())
        return 0
    if args[0] == "--version":
        print(f"lash {__version__}")
        return 0
    if args[0] in ("-sc", "--shell-completion"):
        # The completion script calls `lash -sc query=bash` with the full line in COMP_LINE.
        query = any(a.startswith("query") for a in args[1:])
        if query and _complete_command(os.environ.get("COMP_LINE", "")):
            return 0
        words = os.environ.get("COMP_LINE", "").split()
        name = (
            words[1] if query and len(words) > 1 and words[1] in COMMANDS else next(iter(COMMANDS))
        )
        return _run_app(name, prog, args)
    name = args[0]
    if name not in COMMANDS:
        print(
            f"lash: unknown command {name!r}; choose one of: {', '.join(COMMANDS)}",
            file=sys.stderr,
        )
        return 2
    rest = args[1:]
    error = (
        group_choice_error(rest)
        or preset_command_error(name, rest)
        or unknown_key_error(name, rest)
    )
    if error is None and not any(a.startswith(("--cfg", "--help", "-h", "--info")) for a in rest):
        error = output_dir_error(rest)
    if error:
        print(f"lash {name}: {error}", file=sys.stderr)
        return 2
    return _run_app(name, prog, rest)


def _run_app(name: str, prog: str, args: list[str]) -> int:
    module = importlib.import_module(COMMANDS[name][0])
    sys.argv = [prog, *args]
    try:
        module.app()
    except SystemExit as e:
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
