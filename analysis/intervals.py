"""Comparison intervals for any model: one interval per level, such that two levels' intervals
fail to overlap when (exactly, for equal standard errors; nearly, otherwise) their adjusted
pairwise comparison is significant — MATLAB multcompare's display, from a fit's own all-pairs
comparison table instead of anovan's alone.

A pair's critical difference is the half-width of its adjusted interval on the comparison's
scale: a difference of means (anovan, mixed: intervals on the response scale) or a log odds
ratio (binomial: intervals on the logit scale, shown as probabilities). Aligned-rank
comparisons (ART) have no interval on the response scale, and comparisons with a control only
(Dunnett) do not determine one interval per level: both give None.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.special import expit, logit

from .comparisons import halfwidths

INTERVAL_COLUMNS = ["group", "mean", "low", "high"]


def comparison_intervals(means: pd.DataFrame, table: pd.DataFrame,
                         scale: str) -> pd.DataFrame | None:
    """INTERVAL_COLUMNS per level of `means` (analysis.fit.MEANS_COLUMNS) from the all-pairs
    `table` (group1, group2, lower, upper) of the same factor, on the response scale; `scale`
    is the fit's comparison_scale (difference, odds_ratio or rank)."""
    groups = means["group"].tolist()
    index = {group: i for i, group in enumerate(groups)}
    pairs = [(index.get(a), index.get(b)) for a, b in zip(table["group1"], table["group2"])]
    k = len(groups)
    if scale not in ("difference", "odds_ratio") or len(pairs) != k * (k - 1) // 2 or any(
            i is None or j is None for i, j in pairs):
        return None
    lower, upper = table["lower"].to_numpy(float), table["upper"].to_numpy(float)
    mean = means["mean"].to_numpy(float)
    if scale == "odds_ratio":
        with np.errstate(divide="ignore", invalid="ignore"):
            centre, bounds = logit(mean), (np.log(upper) - np.log(lower)) / 2
    else:
        centre, bounds = mean, (upper - lower) / 2
    width = halfwidths(pairs, bounds, k, np.isfinite(centre))
    low, high = centre - width, centre + width
    if scale == "odds_ratio":
        low, high = expit(low), expit(high)
    return pd.DataFrame({"group": groups, "mean": mean, "low": low, "high": high},
                        columns=INTERVAL_COLUMNS)
