"""The ``baseline`` group: dqn, rnd, dceo, random, frontier, frontier_planned, latent
(conf/baseline/*.yaml)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Annotated, Any

from lash_cli.config import Section, at_least, positive, unit, widths
from lash_cli.config.discover import ExplorerConfig
from lash_cli.config.laplacian import LaplacianConfig
from lash_cli.core.errors import ConfigError

BASELINES = ("dqn", "rnd", "dceo", "random", "frontier", "frontier_planned", "latent")


@dataclass(frozen=True)
class RNDConfig(Section):
    hidden: Annotated[tuple[int, ...], widths()]
    out_dim: Annotated[int, at_least(1)]
    lr: Annotated[float, positive()]
    int_coef: Annotated[float, at_least(0)]
    int_gamma: Annotated[float, unit(high_open=True)]
    obs_clip: Annotated[float, positive()]


@dataclass(frozen=True)
class DCEOConfig(Section):
    option_prob: Annotated[float, unit()]
    termination: Annotated[float, unit(low_open=True)]
    option_gamma: Annotated[float, unit(low_open=True)]
    option_epsilon: Annotated[float, unit()]
    laplacian_every: Annotated[int, at_least(1)]
    batching: Annotated[int, at_least(1)]
    trajectory_capacity: Annotated[int, at_least(2)]
    laplacian: LaplacianConfig


@dataclass(frozen=True)
class BaselineConfig(Section):
    GROUP = "baseline"

    name: str
    rnd: RNDConfig | None = None
    dceo: DCEOConfig | None = None
    latent: ExplorerConfig | None = None  # baseline=latent's cells (conf/explorer/latent.yaml)

    @classmethod
    def parse(cls, m: Mapping[str, Any], prefix: str = "baseline") -> BaselineConfig:
        settings = {str(k): v for k, v in m.items() if k != "name"}
        name = m.get("name")
        if name not in BASELINES:
            raise ConfigError(f"{prefix}={name!r} is unknown: allowed {', '.join(BASELINES)}")
        if name == "rnd":
            return cls(name, rnd=RNDConfig.parse(settings, prefix))
        if name == "dceo":
            return cls(name, dceo=DCEOConfig.parse(settings, prefix))
        if name == "latent":
            if set(settings) != {"latent"}:
                raise ConfigError(
                    f"baseline latent takes only its cells, {prefix}.latent, got {sorted(settings)}"
                )
            latent = ExplorerConfig.parse(settings["latent"], f"{prefix}.latent")
            if latent.name != "latent":
                raise ConfigError(
                    f"{prefix}.latent.name={latent.name} is invalid: must be latent "
                    f"({prefix}.latent holds the cells of baseline=latent)"
                )
            return cls(name, latent=latent)
        if settings:
            raise ConfigError(f"baseline {name} takes no settings, got {sorted(settings)}")
        return cls(name)
