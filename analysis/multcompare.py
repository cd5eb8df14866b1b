"""Pairwise comparisons of population marginal means, like MATLAB `multcompare` on `anovan`.

Every comparison uses the model's MSE and error df (not a one-way test on raw groups). The
critical value depends on `ctype`; the per-mean comparison-interval half-widths follow Hochberg
and Tamhane: numbers M_i with M_i + M_j as close as possible (least squares) to crit·SE(i − j), so
that for equal SEs two intervals are disjoint exactly when the difference is significant.
"""

from __future__ import annotations

import string
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import comparisons, linalg
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # annotations only: anova compares its means through this module
    from .anova import AnovaResult
from .margins import dimension_indices, estimate, margins

CTYPES = comparisons.METHODS

COMPARISON_COLUMNS = ["group1", "group2", "lower", "diff", "upper", "p", "significant"]
"""Columns of `MultCompareResult.comparisons`; diff = mean(group1) − mean(group2) (with a
control: each level against the control, group2)."""

MEANS_COLUMNS = ["group", "mean", "se", "halfwidth", "letters"]
"""Columns of `MultCompareResult.means` (plus one column per dimension factor after `group`);
`letters` is a compact letter display: means sharing a letter do not differ significantly."""


@dataclass(kw_only=True)
class MultCompareResult:
    dimensions: list[str]
    ctype: str
    alpha: float
    means: pd.DataFrame
    comparisons: pd.DataFrame
    critical_value: float
    df_error: int
    mse: float
    control: str | None = None
    alternative: str = "two-sided"


def normalise_ctype(ctype: str) -> str:
    return comparisons.normalise_method(ctype)


def compact_letters(means: np.ndarray, significant: set[tuple[int, int]]) -> list[str]:
    """Compact letter display by insert-and-absorb (Piepho 2004); 'a' marks the highest mean."""
    usable = [i for i in range(len(means)) if np.isfinite(means[i])]
    columns = [frozenset(usable)] if usable else []
    for i, j in sorted(significant):
        split = []
        for col in columns:
            split += [col - {i}, col - {j}] if (i in col and j in col) else [col]
        columns = [c for c in set(split) if c and not any(c < other for other in split)]
    columns.sort(key=lambda c: (-max(means[i] for i in c), sorted(c)))
    alphabet = string.ascii_lowercase + string.ascii_uppercase
    names = [alphabet[n % len(alphabet)] * (1 + n // len(alphabet)) for n in range(len(columns))]
    return ["".join(name for name, col in zip(names, columns) if i in col) for i in range(len(means))]


def _contrast_estimator(result: AnovaResult):
    """Contrast values, SEs, the error df and the contrasts' covariance (MSE · D C Dᵀ)."""
    cov_unscaled = linalg.unscaled_cov(result.fit)

    def estimator(D):
        diff, se, _ = estimate(result, D)
        return diff, se, result.df_error, D @ cov_unscaled @ D.T * result.mse
    return estimator


def _compared(result: AnovaResult, dims: list[str], ctype, alpha, control, alternative):
    """Margins over `dims`, the control's row, and analysis.comparisons' table and family."""
    marginal = margins(result, dims)
    ctrl = comparisons.control_index(marginal.table, dims, control)
    table, family = comparisons.compare_means(
        marginal.table["group"].tolist(), marginal.L, marginal.table["estimable"].to_numpy(),
        _contrast_estimator(result), method=ctype, alpha=alpha, control=ctrl,
        alternative=alternative)
    return marginal, ctrl, table, family


def comparison_table(result: AnovaResult, dims: list[str], *, ctype: str, alpha: float,
                     control: str | None = None,
                     alternative: str = "two-sided") -> pd.DataFrame:
    """The full comparisons table (analysis.comparisons.COLUMNS: diff, se, df, t, p, interval)
    of the marginal means over `dims` of an OLS fit."""
    return _compared(result, dims, ctype, alpha, control, alternative)[2]


def multcompare(result: AnovaResult, dims, *, ctype: str = "tukey-kramer",
                alpha: float = 0.05, control: str | None = None,
                alternative: str = "two-sided") -> MultCompareResult:
    """All pairwise comparisons of the marginal means over `dims` (one factor or several), or
    with `control` (a level, 'F=level' for several dimensions) each level against it;
    ctype dunnett needs a control (see analysis.comparisons)."""
    ctype = normalise_ctype(ctype)
    comparisons.check_alpha(alpha)
    dims = [dims] if isinstance(dims, str) else list(dims)
    dimension_indices(result, dims)
    marginal, ctrl, table, family = _compared(result, dims, ctype, alpha, control, alternative)
    means = marginal.table
    usable = means["estimable"].to_numpy()
    groups = means["group"].tolist()
    crit = comparisons.critical_value(family, result.df_error, alpha)
    means["halfwidth"] = (comparisons.halfwidths(comparisons.pairs(len(means)),
                                                 crit * table["se"].to_numpy(), len(means),
                                                 usable) if ctrl is None else np.nan)
    significant = comparisons.significant_pairs(table, len(means), ctrl)
    means["letters"] = compact_letters(means["mean"].to_numpy(), significant)
    means = means.drop(columns="estimable")
    return MultCompareResult(dimensions=dims, ctype=ctype, alpha=alpha, means=means,
                             comparisons=table[COMPARISON_COLUMNS], critical_value=crit,
                             df_error=result.df_error, mse=result.mse,
                             control=None if ctrl is None else groups[ctrl],
                             alternative=alternative)
