"""The typed schema of every config group, checked before torch or MiniGrid is imported.

Every default is written once, in conf/*.yaml: that is what a user reads, overrides and sees
in ``lash COMMAND --cfg job``. The dataclasses here hold no defaults; they give each key its
type and its rule, and :meth:`Section.parse` checks a composed mapping against them in one
style: an unknown, missing or wrongly typed key, or a value outside its rule, is one line
naming the key and what would be right. Code and tests that build a config outside Hydra
start from the shipped YAML (:meth:`Section.of`), so they cannot drift from it either."""

from __future__ import annotations

import dataclasses
import functools
import re
import typing
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar, TypeVar

from lash_cli.core.errors import ConfigError

T = TypeVar("T", bound="Section")


def config_dir() -> Path:
    """conf/ inside an installed package, else the repository's conf/ (editable install)."""
    package = Path(__file__).resolve().parents[1]
    for candidate in (package / "conf", package.parents[1] / "conf"):
        if (candidate / "discover.yaml").is_file():
            return candidate
    raise FileNotFoundError(f"lash cannot find its conf/ folder near {package}")


@functools.lru_cache(maxsize=64)
def _read(path: str) -> dict[str, Any]:
    import yaml

    data = yaml.safe_load((config_dir() / f"{path}.yaml").read_text()) or {}
    return {k: v for k, v in data.items() if k != "defaults"}


def defaults(path: str, *keys: str) -> dict[str, Any]:
    """The values a shipped YAML file sets (its ``defaults:`` list left out), e.g.
    ``defaults("agent/dqn")`` or ``defaults("discover", "skills")``."""
    node: Any = _read(path)
    for key in keys:
        node = node[key]
    return dict(node)


@dataclasses.dataclass(frozen=True)
class Rule:
    """What a field's value must satisfy, attached as ``Annotated[type, Rule(...)]``;
    ``must_be`` completes "... is invalid: must be"."""

    must_be: str
    test: Callable[[Any], bool]


@dataclasses.dataclass(frozen=True)
class OneOf:
    """A field whose value must be one of ``choices``."""

    choices: tuple[str, ...]


def one_of(*choices: str) -> OneOf:
    return OneOf(choices)


def at_least(low: float) -> Rule:
    return Rule(f">= {low}", lambda v: v >= low)


def positive() -> Rule:
    return Rule("> 0", lambda v: v > 0)


def unit(low_open: bool = False, high_open: bool = False) -> Rule:
    """A number in [0, 1], with either end open."""
    text = f"in {'(' if low_open else '['}0, 1{')' if high_open else ']'}"
    return Rule(
        text, lambda v: (v > 0 if low_open else v >= 0) and (v < 1 if high_open else v <= 1)
    )


def device_name() -> Rule:
    """Where networks run (:mod:`lash_cli.core.device`): checked here without torch."""
    return Rule(
        "cpu, auto, cuda or cuda:N", lambda v: bool(re.fullmatch(r"cpu|auto|cuda(:\d+)?", v))
    )


def widths() -> Rule:
    return Rule("a non-empty list of positive widths", lambda v: len(v) >= 1 and min(v) >= 1)


_TYPE_NAMES = {int: "an integer", float: "a number", bool: "true or false", str: "a string"}


def _convert(key: str, value: Any, hint: Any) -> Any:
    """``value`` checked against a field annotation and converted (an int is accepted as a
    float, a list as a tuple)."""
    args = typing.get_args(hint)
    optional = type(None) in args
    base = next((a for a in args if a is not type(None)), hint) if optional else hint
    if value is None and optional:
        return None
    kinds = [a for a in args if a is not type(None)] if optional else []
    if len(kinds) > 1:  # ``str | int | None``: whichever of them the value is
        if any(isinstance(value, k) and not isinstance(value, bool) for k in kinds):
            return value
        named = " or ".join(_TYPE_NAMES[k] for k in kinds)
        raise ConfigError(f"{key}={value!r} is invalid: must be {named} or null")
    if typing.get_origin(base) is tuple and typing.get_args(base)[0] is str:
        if isinstance(value, str) or not isinstance(value, Sequence):
            raise ConfigError(f"{key}={value!r} is invalid: must be a list")
        return tuple(str(v) for v in value)
    if typing.get_origin(base) is tuple:
        ok = not isinstance(value, str) and isinstance(value, Sequence)
        if not ok or not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            raise ConfigError(f"{key}={value!r} is invalid: must be a list of integers")
        return tuple(value)
    if typing.get_origin(base) is list:
        if isinstance(value, str) or not isinstance(value, Sequence):
            raise ConfigError(f"{key}={value!r} is invalid: must be a list")
        return [str(v) for v in value]
    if base in _TYPE_NAMES:
        ok = isinstance(value, base) and not (base is int and isinstance(value, bool))
        if base is float and isinstance(value, int) and not isinstance(value, bool):
            return float(value)
        if not ok:
            none = " or null" if optional else ""
            raise ConfigError(f"{key}={value!r} is invalid: must be {_TYPE_NAMES[base]}{none}")
    return value


class Section:
    """A config group's schema. Subclasses are frozen dataclasses without defaults whose fields
    carry their rule as ``Annotated[type, Rule | OneOf]``; cross-field rules go in
    :meth:`check`."""

    GROUP: ClassVar[str] = ""

    @classmethod
    def parse(cls: type[T], m: Mapping[str, Any], prefix: str = "") -> T:
        """Check a mapping (a dict or an OmegaConf node) and build the section."""
        prefix = prefix or cls.GROUP
        if not isinstance(m, Mapping):
            raise ConfigError(f"{prefix}: expected a mapping of settings, got {type(m).__name__}")
        fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
        unknown = sorted(str(k) for k in m if k not in fields)
        if unknown:
            named = ", ".join(f"{prefix}.{k}" if prefix else k for k in unknown)
            raise ConfigError(f"unknown key {named}: allowed keys are {', '.join(fields)}")
        hints = typing.get_type_hints(cls)
        extras = typing.get_type_hints(cls, include_extras=True)
        values: dict[str, Any] = {}
        for name in fields:
            key = f"{prefix}.{name}" if prefix else name
            hint = hints[name]
            rules = getattr(extras[name], "__metadata__", ())
            if name not in m:
                if type(None) in typing.get_args(hint):
                    values[name] = None
                    continue
                raise ConfigError(f"{key} is missing: it needs a value (see conf/)")
            sub = typing.get_args(hint)[0] if typing.get_args(hint) else hint
            if isinstance(sub, type) and issubclass(sub, Section):
                values[name] = None if m[name] is None else sub.parse(m[name], key)
                continue
            value = _convert(key, m[name], hint)
            for r in rules if value is not None else ():
                if isinstance(r, OneOf) and value not in r.choices:
                    raise ConfigError(f"{key}={value!r} is unknown: allowed {', '.join(r.choices)}")
                if isinstance(r, Rule) and not r.test(value):
                    raise ConfigError(f"{key}={value!r} is invalid: must be {r.must_be}")
            values[name] = value
        section = cls(**values)
        section.check(prefix)
        return section

    def check(self, prefix: str) -> None:
        """Rules between fields; raise a one-line :class:`ConfigError`."""

    @classmethod
    def of(cls: type[T], option: str, **overrides: Any) -> T:
        """The shipped ``conf/<GROUP>/<option>.yaml`` with ``overrides``, checked."""
        return cls.parse({**defaults(f"{cls.GROUP}/{option}"), **overrides})

    def replace(self: T, **changes: Any) -> T:
        return dataclasses.replace(self, **changes)  # type: ignore[type-var]

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)  # type: ignore[call-overload]
