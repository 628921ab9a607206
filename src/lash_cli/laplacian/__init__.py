"""Laplacian representation learning: f: S -> R^d whose columns approximate the smallest
eigenvectors of the state graph's Laplacian (GGDO, eq. 3 of the LaSH paper, or ALLO), plus the
exact eigenvectors and the scores that say how close a learned encoder is.

Modules: ``objectives`` (the losses as pure functions), ``trainer`` and ``exact``. The encoder
is a network of :mod:`lash_cli.core.networks`; the config is in :mod:`lash_cli.config`."""
