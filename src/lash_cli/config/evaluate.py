"""`lash evaluate` (conf/evaluate.yaml)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

from lash_cli.config import Section, at_least, one_of
from lash_cli.core.errors import ConfigError


@dataclass(frozen=True)
class EvaluateConfig(Section):
    command: str
    runs: list[str]
    group_by: list[str]
    sort: str
    layouts: Annotated[str, one_of("separate", "pooled")]
    only_env: str | None
    paired: str | None
    suite: str | None
    figures: bool
    discover_figures: Annotated[int, at_least(0)]
    walk_steps: Annotated[int, at_least(0)]
    resamples: Annotated[int, at_least(1)]
    seed: int

    @classmethod
    def parse(cls, m: Mapping[str, Any], prefix: str = "") -> EvaluateConfig:
        values = dict(m)
        for key in ("runs", "group_by"):
            v = values.get(key)
            many = isinstance(v, list | tuple)
            values[key] = [] if v in (None, "") else (list(v) if many else [v])
        if not values["runs"]:
            raise ConfigError("runs is empty: pass runs=<folder or glob> or runs=[a,b]")
        return super().parse(values, prefix)
