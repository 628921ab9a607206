"""Exact eigenvectors of an enumerated state graph and the scores that compare a learned encoder
with them. Near-equal eigenvalues make single eigenvectors ill-defined (any rotation inside their
eigenspace is equally right), so such groups are scored as spans."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from lash_cli.core.networks import Encoder

DENSE_MAX = 6000
"""Graphs up to this many states are solved densely (exact to rounding); larger ones by
sparse shift-invert Lanczos, since a dense n x n matrix costs 8 n^2 bytes and n^3 time."""


def exact_eigenvectors(
    laplacian: np.ndarray | sp.spmatrix, k: int
) -> tuple[np.ndarray, np.ndarray]:
    """The k smallest eigenpairs of a symmetric Laplacian (dense or sparse): eigenvalues (k,)
    ascending and unit-norm eigenvectors (n, k). Signs are fixed (largest-magnitude entry
    positive) so exports and heatmaps are reproducible."""
    if laplacian.ndim != 2 or laplacian.shape[0] != laplacian.shape[1]:
        raise ValueError(f"laplacian must be square, got shape {laplacian.shape}")
    n = laplacian.shape[0]
    if not 1 <= k <= n:
        raise ValueError(f"k must be in [1, {n}], got {k}")
    if sp.issparse(laplacian) and n > DENSE_MAX and k < n - 1:
        lap_s = sp.csc_matrix(laplacian, dtype=np.float64)
        # shift just below 0: L is positive semi-definite, so its smallest eigenvalues are
        # the largest of (L + 0.01 I)^-1
        eigvals, eigvecs = spla.eigsh(lap_s, k=k, sigma=-0.01, which="LM")
        order = np.argsort(eigvals)
        eigvals, eigvecs = eigvals[order], eigvecs[:, order]
    else:
        lap = np.asarray(
            laplacian.toarray() if sp.issparse(laplacian) else laplacian,  # type: ignore[union-attr]
            np.float64,
        )
        eigvals, eigvecs = np.linalg.eigh(0.5 * (lap + lap.T))
        eigvals, eigvecs = eigvals[:k], eigvecs[:, :k]
    eigvecs = eigvecs / np.linalg.norm(eigvecs, axis=0, keepdims=True)
    peak = eigvecs[np.abs(eigvecs).argmax(axis=0), np.arange(k)]
    eigvecs = eigvecs * np.where(peak < 0, -1.0, 1.0)
    return eigvals, eigvecs


def _orthonormal_basis(a: np.ndarray, rtol: float = 1e-8) -> np.ndarray:
    """Orthonormal basis of span(a). SVD rather than plain QR so a collapsed (rank-deficient)
    representation is not credited with arbitrary extra directions; equal to QR's span otherwise."""
    u, s, _ = np.linalg.svd(np.asarray(a, np.float64), full_matrices=False)
    if s.size == 0 or s[0] == 0.0:
        return u[:, :0]
    return u[:, s > rtol * s[0]]


def subspace_overlap(learned: np.ndarray, exact: np.ndarray) -> float:
    """Mean squared canonical correlation between the column spans of two (n, k) matrices:
    1 when the spans coincide (whatever the basis), 0 when they are orthogonal. Missing rank in
    ``learned`` counts as zero correlation."""
    learned = np.asarray(learned, np.float64)
    exact = np.asarray(exact, np.float64)
    if learned.ndim == 1:
        learned = learned[:, None]
    if exact.ndim == 1:
        exact = exact[:, None]
    if learned.shape[0] != exact.shape[0]:
        raise ValueError(f"row counts differ: {learned.shape} vs {exact.shape}")
    k = exact.shape[1]
    q_exact = _orthonormal_basis(exact)
    q_learned = _orthonormal_basis(learned)
    sv = np.linalg.svd(q_learned.T @ q_exact, compute_uv=False)
    return float(np.clip(np.sum(sv**2) / k, 0.0, 1.0))


def per_vector_cosine(learned: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """|cos| between matching columns (an eigenvector's sign is arbitrary)."""
    learned = np.asarray(learned, np.float64)
    exact = np.asarray(exact, np.float64)
    if learned.shape != exact.shape:
        raise ValueError(f"shapes differ: {learned.shape} vs {exact.shape}")
    norms = np.linalg.norm(learned, axis=0) * np.linalg.norm(exact, axis=0)
    dots = np.abs(np.sum(learned * exact, axis=0))
    return np.where(norms > 0, dots / np.where(norms > 0, norms, 1.0), 0.0)


def eigenvalue_groups(eigvals: np.ndarray, rel_tol: float = 0.1) -> list[list[int]]:
    """Indices of consecutive (ascending) eigenvalues whose relative gap
    (λ_{i+1} - λ_i) / |λ_{i+1}| is below ``rel_tol``, e.g. FourRooms' λ2≈λ3."""
    vals = np.asarray(eigvals, np.float64)
    if vals.size == 0:
        return []
    groups: list[list[int]] = [[0]]
    for i in range(1, vals.size):
        scale = max(abs(vals[i]), abs(vals[i - 1]))
        gap = abs(vals[i] - vals[i - 1])
        if scale == 0 or gap < rel_tol * scale:
            groups[-1].append(i)
        else:
            groups.append([i])
    return groups


def quality(
    encoder: Encoder,
    obs: np.ndarray,
    laplacian: np.ndarray | sp.spmatrix,
    ks: Sequence[int] = (4, 8),
    rel_tol: float = 0.1,
) -> dict[str, float]:
    """Score an encoder against the exact eigenvectors of the enumerated graph.

    Row i of ``obs`` must be state i of ``laplacian``. Keys: ``overlap_<k>`` (first k spans, for
    k <= d), ``cosine_<i>`` (i = 1..d, 1 = constant), ``group_overlap_<i>-<j>`` (1-based inclusive
    eigenvalue groups of near-equal eigenvalues within the first d; singletons included)."""
    learned = encoder.embed(obs).astype(np.float64)
    n, d = learned.shape
    lap = laplacian
    if lap.shape != (n, n):
        raise ValueError(f"obs has {n} rows but the laplacian is {lap.shape}")
    k_max = min(d, n)
    eigvals, exact = exact_eigenvectors(lap, k_max)
    out: dict[str, float] = {}
    for k in ks:
        if k <= k_max:
            out[f"overlap_{k}"] = subspace_overlap(learned[:, :k], exact[:, :k])
    cosines = per_vector_cosine(learned[:, :k_max], exact)
    for i, c in enumerate(cosines, start=1):
        out[f"cosine_{i}"] = float(c)
    for group in eigenvalue_groups(eigvals, rel_tol):
        key = f"group_overlap_{group[0] + 1}-{group[-1] + 1}"
        out[key] = subspace_overlap(learned[:, group], exact[:, group])
    return out
