"""Residual diagnostics of a fitted ANOVA: residuals, QQ data, normality and equal-variance tests,
a Box-Cox suggestion, and warnings in plain words when an assumption looks violated."""

from __future__ import annotations

import warnings as _warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy import optimize, stats

from .anova import AnovaResult

RESIDUAL_COLUMNS = ["row", "fitted", "residual", "standardized"]
"""`row` is the index label of the row in the input table; standardized = residual / √MSE."""
TEST_COLUMNS = ["test", "grouping", "statistic", "p"]
"""Shapiro–Wilk on all residuals; Levene (median-centred, Brown–Forsythe) and Bartlett on the
residuals grouped by cell (when replicated) and by the levels of each factor."""

_NICE_LAMBDAS = {-2.0: "1/y²", -1.0: "1/y", -0.5: "1/√y", 0.0: "log(y)", 0.5: "√y", 1.0: "y (none)",
                 2.0: "y²"}


@dataclass
class Diagnostics:
    response: str
    residuals: pd.DataFrame
    qq: pd.DataFrame  # theoretical normal quantiles vs sorted standardized residuals
    tests: pd.DataFrame
    boxcox: dict
    warnings: list[str] = field(default_factory=list)


def _qq(standardized: np.ndarray) -> pd.DataFrame:
    n = len(standardized)
    positions = (np.arange(1, n + 1) - 0.5) / n if n else np.zeros(0)
    return pd.DataFrame({"theoretical": stats.norm.ppf(positions), "sample": np.sort(standardized)})


def _group_tests(residuals: np.ndarray, labels: np.ndarray, grouping: str) -> list[dict]:
    groups = [residuals[labels == g] for g in np.unique(labels)]
    groups = [g for g in groups if len(g) >= 2]
    if len(groups) < 2 or all(np.ptp(g) == 0 for g in groups):
        return []
    rows = []
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore")
        lev = stats.levene(*groups, center="median")
        rows.append({"test": "Levene", "grouping": grouping, "statistic": lev.statistic,
                     "p": lev.pvalue})
        if all(np.var(g) > 0 for g in groups):
            bart = stats.bartlett(*groups)
            rows.append({"test": "Bartlett", "grouping": grouping, "statistic": bart.statistic,
                         "p": bart.pvalue})
    return rows


def _tests(result: AnovaResult, residuals: np.ndarray) -> pd.DataFrame:
    rows = []
    if len(residuals) >= 3 and np.ptp(residuals) > 0:
        with _warnings.catch_warnings():  # scipy warns that p is approximate above 5000 rows
            _warnings.simplefilter("ignore")
            sw = stats.shapiro(residuals)
        rows.append({"test": "Shapiro-Wilk", "grouping": "all", "statistic": sw.statistic,
                     "p": sw.pvalue})
    if (result.cell_counts >= 2).sum() >= 2:
        rows += _group_tests(residuals, result.cell_of_row, "cell")
    for j, name in enumerate(result.factors):
        rows += _group_tests(residuals, result.data.codes[:, j], name)
    return pd.DataFrame(rows, columns=TEST_COLUMNS)


def _model_rss(result: AnovaResult, z: np.ndarray) -> float:
    """Residual SS of the same model fitted to a transformed response (same cells, same design)."""
    cells, counts, U = result.cell_of_row, result.cell_counts, result.fit.U
    means = np.bincount(cells, weights=z) / counts
    within = float(((z - means[cells]) ** 2).sum())
    zw = means * np.sqrt(counts)
    between = zw - U @ (U.T @ zw)
    return within + float(between @ between)


def boxcox_suggestion(result: AnovaResult) -> dict:
    """Box-Cox λ maximising the profile likelihood of the fitted model, its 95 % interval, and
    the nearest conventional transform. Needs a positive response."""
    y = result.data.y
    if len(y) < 3 or np.any(y <= 0) or np.ptp(y) == 0:
        return {"applicable": False, "lambda": None, "ci": None, "suggested": None,
                "transform": None, "reason": "Box-Cox needs a positive, non-constant response"}
    logs = np.log(y)
    gm = logs.sum()

    def loglik(lam: float) -> float:
        z = logs if abs(lam) < 1e-8 else (y**lam - 1) / lam
        rss = max(_model_rss(result, z), 1e-300)
        return -len(y) / 2 * np.log(rss / len(y)) + (lam - 1) * gm

    best = optimize.minimize_scalar(lambda v: -loglik(v), bounds=(-3, 3), method="bounded")
    lam, top = float(best.x), -float(best.fun)
    grid = np.linspace(-3, 3, 241)
    cutoff = stats.chi2.ppf(0.95, 1) / 2  # once: scipy's ppf costs more than a loglik
    inside = grid[[top - loglik(g) <= cutoff for g in grid]]
    ci = [float(inside.min()), float(inside.max())] if len(inside) else [lam, lam]
    nice = min(_NICE_LAMBDAS, key=lambda v: abs(v - lam))
    return {"applicable": True, "lambda": lam, "ci": ci, "suggested": nice,
            "transform": _NICE_LAMBDAS[nice], "needed": not ci[0] <= 1.0 <= ci[1]}


def _plain_warnings(response: str, tests: pd.DataFrame, boxcox: dict, alpha: float) -> list[str]:
    notes = []
    for row in tests.itertuples():
        if not (np.isfinite(row.p) and row.p < alpha):
            continue
        if row.test == "Shapiro-Wilk":
            notes.append(f"The residuals of {response} do not look normally distributed "
                         f"(Shapiro-Wilk p = {row.p:.3g}).")
        elif row.test == "Levene":
            where = "cells" if row.grouping == "cell" else f"levels of {row.grouping}"
            notes.append(f"The spread of {response} differs between {where} "
                         f"(Levene p = {row.p:.3g}); F tests and intervals may be off.")
    if notes and boxcox.get("applicable") and boxcox.get("needed"):
        notes.append(f"A Box-Cox transform may help: λ ≈ {boxcox['lambda']:.2f}, i.e. analyse "
                     f"{boxcox['transform'].replace('y', response)} instead of {response}.")
    return notes


def diagnose(result: AnovaResult, alpha: float = 0.05) -> Diagnostics:
    """Residual checks of a fitted ANOVA (`alpha` decides when a warning is written)."""
    fitted, residuals = result.fitted, result.residuals
    scale = np.sqrt(result.mse) if result.mse > 0 else np.nan
    standardized = residuals / scale
    frame = pd.DataFrame({"row": result.data.index, "fitted": fitted, "residual": residuals,
                          "standardized": standardized}, columns=RESIDUAL_COLUMNS)
    if not np.isfinite(scale):
        note = (f"{result.response}: the model leaves no residual degrees of freedom, so its "
                "assumptions cannot be checked.")
        return Diagnostics(result.response, frame, _qq(np.zeros(0)),
                           pd.DataFrame(columns=TEST_COLUMNS), boxcox_suggestion(result), [note])
    tests = _tests(result, residuals)
    boxcox = boxcox_suggestion(result)
    return Diagnostics(result.response, frame, _qq(standardized), tests, boxcox,
                       _plain_warnings(result.response, tests, boxcox, alpha))
