"""Laplacian representation learning: f: S -> R^d whose columns approximate the smallest
eigenvectors of the state graph's Laplacian (GGDO, eq. 3 of the LaSH paper, or ALLO), plus the
exact eigenvectors and the scores that say how close a learned encoder is.

Modules: ``config`` (LaplacianConfig, torch-free), ``encoder``, ``objectives``, ``trainer`` and
``exact``."""
