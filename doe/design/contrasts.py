"""Contrasts between a factor's levels in a model's coefficient space, and how precisely a
design estimates them. Pure numpy.

A level's marginal mean over a set of grid cells is the mean of their model rows times the
coefficients, so the difference of two levels' marginal means is the contrast row
``mean(X[at == a]) - mean(X[at == b])``. Its variance under a design with model matrix D is
``c' (D'D)^{-1} c`` in units of the error variance sigma^2, whatever the coding.
"""

from __future__ import annotations

import numpy as np


def level_contrast(X: np.ndarray, at: np.ndarray, a: str, b: str) -> np.ndarray | None:
    """The contrast row (p,) of level `a` minus level `b` of one factor, marginal over the
    grid rows `X` (n, p) whose levels of that factor are `at` (n,); None when a level is
    absent from the grid."""
    if not (at == a).any() or not (at == b).any():
        return None
    return X[at == a].mean(axis=0) - X[at == b].mean(axis=0)


def contrast_variances(design: np.ndarray, contrasts: np.ndarray) -> np.ndarray:
    """Variance (k,) of each contrast row (k, p) estimated from the runs' model matrix
    `design` (N, p), in units of sigma^2; infinite where the design cannot estimate it."""
    info = design.T @ design
    try:
        solved = np.linalg.solve(info, contrasts.T)
    except np.linalg.LinAlgError:
        return np.full(len(contrasts), np.inf)
    return np.einsum("kp,pk->k", contrasts, solved)


def width_ratio(design: np.ndarray, grid: np.ndarray, contrasts: np.ndarray) -> float:
    """How much wider the contrasts' intervals are with the runs `design` than with the runs
    `grid` (every cell of the full grid), at one error variance: the square root of the ratio
    of their mean variances (1.0: as precise as the full grid); NaN when the full grid
    cannot estimate them, infinite when only the design cannot."""
    full = contrast_variances(grid, contrasts).mean()
    if not np.isfinite(full) or full <= 0:
        return float("nan")
    return float(np.sqrt(contrast_variances(design, contrasts).mean() / full))
