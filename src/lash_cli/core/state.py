"""Checkpoint state: every stateful part of lash has ``state_dict()`` and
``load_state_dict(state)``, where a state is a nested dict of numpy arrays and JSON values.
:func:`flatten` splits one into the arrays and the JSON that a checkpoint file holds
(:mod:`lash_cli.runs`), :func:`unflatten` joins them again. The helpers here give that form to
torch modules, optimizers and random generators."""

from __future__ import annotations

from typing import Any, Protocol

import numpy as np
import torch

State = dict[str, Any]
SEP = "/"  # path separator of flattened array names (torch's own names use dots)


class Stateful(Protocol):
    def state_dict(self) -> State: ...

    def load_state_dict(self, state: State) -> None: ...


def flatten(state: State) -> tuple[dict[str, np.ndarray], State]:
    """``(arrays by path, the rest)``: every numpy array leaf moves to ``arrays``."""
    arrays: dict[str, np.ndarray] = {}

    def walk(node: Any, path: str) -> Any:
        if isinstance(node, np.ndarray):
            arrays[path] = node
            return None
        if isinstance(node, dict):
            out = {}
            for k, v in node.items():
                key = str(k)
                if SEP in key:
                    raise ValueError(f"state key {key!r} contains {SEP!r}")
                kept = walk(v, f"{path}{SEP}{key}" if path else key)
                if kept is not None or not isinstance(v, np.ndarray):
                    out[key] = kept
            return out
        return node

    return arrays, walk(state, "")


def unflatten(arrays: dict[str, np.ndarray], rest: State) -> State:
    """The inverse of :func:`flatten`."""
    state: State = dict(rest)
    for path, value in arrays.items():
        *parents, leaf = path.split(SEP)
        node = state
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = value
    return state


def module_state(module: torch.nn.Module) -> State:
    return {k: v.detach().cpu().numpy().copy() for k, v in module.state_dict().items()}


def load_module_state(module: torch.nn.Module, state: State) -> None:
    keys = module.state_dict().keys()
    module.load_state_dict({k: torch.from_numpy(np.array(state[k])) for k in keys})


def optimizer_state(optim: torch.optim.Optimizer) -> State:
    sd = optim.state_dict()
    slots = {
        str(i): {k: v.detach().cpu().numpy().copy() for k, v in slot.items()}
        for i, slot in sd["state"].items()
    }
    return {"slots": slots, "param_groups": sd["param_groups"]}


def load_optimizer_state(optim: torch.optim.Optimizer, state: State) -> None:
    slots = {
        int(i): {k: torch.from_numpy(np.array(v)) for k, v in slot.items()}
        for i, slot in state.get("slots", {}).items()
    }
    optim.load_state_dict({"state": slots, "param_groups": state["param_groups"]})


def generator_state(rng: np.random.Generator) -> State:
    return dict(rng.bit_generator.state)


def load_generator_state(rng: np.random.Generator, state: State) -> None:
    rng.bit_generator.state = state


class RandomState:
    """A run's random generators: its numpy generator and torch's global one."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng

    def state_dict(self) -> State:
        return {"numpy": generator_state(self.rng), "torch": torch.get_rng_state().numpy()}

    def load_state_dict(self, state: State) -> None:
        load_generator_state(self.rng, state["numpy"])
        torch.set_rng_state(torch.from_numpy(np.array(state["torch"])))
