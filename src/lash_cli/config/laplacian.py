"""The ``laplacian`` group: how f: S → R^d is learned (conf/laplacian/*.yaml, docs/laplacian.md)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from lash_cli.config import Section, at_least, one_of, positive, unit, widths

OBJECTIVES = ("ggdo", "allo")


@dataclass(frozen=True)
class LaplacianConfig(Section):
    GROUP = "laplacian"

    objective: Annotated[str, one_of(*OBJECTIVES)]
    d: Annotated[int, at_least(2)]
    hidden: Annotated[tuple[int, ...], widths()]
    lr: Annotated[float, positive()]
    batch_size: Annotated[int, at_least(1)]
    steps: Annotated[int, at_least(0)]
    offset_lambda: Annotated[float, unit(high_open=True)]
    beta: Annotated[float, at_least(0)]
    barrier: Annotated[float, at_least(0)]
    dual_lr: Annotated[float, at_least(0)]
    dual_clip: Annotated[float, positive()]
    lr_final: Annotated[float, unit()]
    log_every: Annotated[int, at_least(1)]
    progress_every: Annotated[int, at_least(1)]
