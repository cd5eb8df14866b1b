"""Screening of two-level factorial designs: effects, Lenth's PSE and half-normal scores.

A two-level full factorial or regular fractional factorial (2^k or 2^(k-p), replicated or not)
is summarised by its effects: for every main effect and interaction, the mean response at the
"+" end of its ±1 contrast column minus the mean at the "−" end. Without replicates there is no
error term to test them against, so the effects are judged against each other with Lenth's
(1989) pseudo standard error, the margin of error (ME) and the simultaneous margin of error
(SME), and drawn on a half-normal or Pareto chart (`analysis.report.effects_figures`). With
replicates, each effect is standardised by its standard error from the pure-error mean square
(`standardized_effects`: the t of its coefficient, as Minitab's "Pareto chart of the
standardized effects" and its reference line t_{1−α/2, df}).

Written by hand because no library here does it: statsmodels and scipy have no Lenth PSE, no
alias table of a fractional factorial and no half-normal effect plot. The formulas follow R's
BsMD::LenthPlot exactly (strict `<` in the trimming, d = m/3 not rounded, t quantiles), so the
numbers match its printed output.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from math import comb

import numpy as np
import pandas as pd
from scipy import stats

from .data import prepare
from .design import term_name
from .errors import AnalysisError

MAX_TERMS = 100_000  # enumerating 2^k - 1 contrast columns is cheap up to k = 16

EFFECT_COLUMNS = ["term", "effect", "abs_effect", "order", "aliases"]


def _terms(k: int, max_order: int) -> list[tuple[int, ...]]:
    return [t for order in range(1, max_order + 1) for t in itertools.combinations(range(k), order)]


def two_level_effects(df: pd.DataFrame, response: str, factors: list[str], *,
                      max_order: int | None = None,
                      levels: dict[str, list] | None = None) -> pd.DataFrame:
    """Effects of a two-level factorial or regular fractional factorial design.

    Each factor must have exactly two levels; the first is coded −1 and the second +1, in the
    order `levels[factor]` gives, else a categorical's order, else sorted (numbers numerically,
    so −1 < 1 and 10 < 20; text alphabetically). The contrast column of an interaction is the
    product of its factors' columns, and its effect is mean(y at +1) − mean(y at −1), which for
    an orthogonal design equals twice the least-squares coefficient.

    All terms up to `max_order` (default: every order, 1 to k) are formed. Terms whose columns
    are identical or negated (aliased, in a fraction) are reported once, under the first name in
    order (lowest order, then factor position), with the others in `aliases` (comma-separated,
    a leading '-' where the alias column is the negative); terms whose column is constant are
    aliased with the mean (the defining relation) and are not effects: they are listed in
    `result.attrs["defining_relation"]`, e.g. ['A*B*C*D'] for the fraction D = ABC, or
    ['-A*B*C*D'] for D = −ABC.

    Returns columns term, effect, abs_effect, order, aliases, in term order. Raises
    AnalysisError for a factor without exactly two levels, or a design whose contrast columns
    are neither orthogonal nor aliased (unbalanced, missing runs, or a non-regular design such
    as a Plackett–Burman, whose main effects alone can be had with max_order=1).
    """
    prepared = prepare(df, response, factors, levels)
    for name, lv in zip(prepared.factors, prepared.levels):
        if len(lv) != 2:
            shown = ", ".join(lv[:6]) + (", …" if len(lv) > 6 else "")
            raise AnalysisError(f"factor '{name}' has {len(lv)} level(s) ({shown}); "
                                "two-level effects need exactly two")
    k, n = len(factors), len(prepared.y)
    if max_order is None:
        max_order = k
    if not isinstance(max_order, (int, np.integer)) or isinstance(max_order, bool) \
            or max_order < 1:
        raise AnalysisError(f"max_order must be a positive integer, got {max_order!r}")
    max_order = min(int(max_order), k)
    n_terms = sum(comb(k, r) for r in range(1, max_order + 1))
    if n_terms > MAX_TERMS:
        raise AnalysisError(f"{k} factors give {n_terms} terms up to order {max_order}; "
                            "pass a smaller max_order (e.g. 2 or 3)")

    x = 2 * prepared.codes.astype(np.int8) - 1  # (n, k): level 0 -> -1, level 1 -> +1
    for j, name in enumerate(factors):
        plus = int((x[:, j] > 0).sum())
        if plus != n - plus:
            lv = prepared.levels[j]
            raise AnalysisError(f"factor '{name}' is not balanced ({n - plus} runs at '{lv[0]}', "
                                f"{plus} at '{lv[1]}'): not a regular two-level design")
    terms = _terms(k, max_order)
    columns: dict[tuple[int, ...], np.ndarray] = {}
    for t in terms:  # every column is its prefix's column times one factor
        columns[t] = x[:, t[0]] if len(t) == 1 else columns[t[:-1]] * x[:, t[-1]]
    X = np.stack([columns[t] for t in terms], axis=1)  # (n, n_terms) of ±1
    names = [term_name(t, factors) for t in terms]

    sign = X[0].copy()  # each column up to sign: normalised to +1 in the first run
    keys = X * sign
    constant = (keys == 1).all(axis=0)
    defining = [("" if sign[i] > 0 else "-") + names[i] for i in np.flatnonzero(constant)]

    _, first, group = np.unique(keys.T, axis=0, return_index=True, return_inverse=True)
    group = np.asarray(group).ravel()
    reps = sorted(i for i in first if not constant[i])  # first term of each group, term order
    R = X[:, reps].astype(float)
    gram = R.T @ R / n
    off = np.abs(gram - np.eye(len(reps)))
    if off.size and off.max() > 1e-9:
        a, b = np.unravel_index(np.argmax(off), off.shape)
        raise AnalysisError(
            f"contrast columns {names[reps[a]]} and {names[reps[b]]} are neither orthogonal nor "
            f"aliased (correlation {gram[a, b]:.3g}): not a regular two-level design"
            + (" (try max_order=1 for main effects only)" if max_order > 1 else ""))

    y = prepared.y
    rows = []
    for i in reps:
        plus = X[:, i] > 0
        effect = float(y[plus].mean() - y[~plus].mean())
        others = [("" if sign[j] * sign[i] > 0 else "-") + names[j]
                  for j in np.flatnonzero(group == group[i]) if j != i]
        rows.append({"term": names[i], "effect": effect, "abs_effect": abs(effect),
                     "order": len(terms[i]), "aliases": ", ".join(others)})
    out = pd.DataFrame(rows, columns=EFFECT_COLUMNS)
    out.attrs["defining_relation"] = defining
    out.attrs["n_runs"] = n
    out.attrs["dropped"] = prepared.dropped
    return out


@dataclass(frozen=True, kw_only=True)
class Lenth:
    """Lenth's (1989) pseudo standard error of m effects and the margins of error built on it.

    With c the m effects:
      s0  = 1.5 · median |c_j|
      PSE = 1.5 · median { |c_j| : |c_j| < 2.5 · s0 }   (strict <, as BsMD::LenthPlot)
      d   = m / 3                                       (not rounded)
      ME  = t_{1−α/2, d} · PSE                          (individual margin of error)
      SME = t_{γ, d} · PSE,  γ = (1 + (1 − α)^{1/m}) / 2 (simultaneous margin of error)
    `t_ratios` are effect / PSE, in the order the effects were given.
    """

    alpha: float
    m: int
    s0: float
    pse: float
    df: float
    me: float
    sme: float
    t_ratios: np.ndarray = field(repr=False)


def lenth(effects, alpha: float = 0.05) -> Lenth:
    """Lenth's PSE, ME and SME of `effects`, following Lenth (1989) and BsMD::LenthPlot.

    Lenth, R. V. (1989). Quick and easy analysis of unreplicated factorials. Technometrics
    31(4), 469–473. Formulas in `Lenth`'s docstring. Raises AnalysisError when the PSE is 0
    (half or more of the effects are exactly zero), since no effect can then be judged.
    """
    c = np.asarray(effects, dtype=float).ravel()
    if c.size == 0 or not np.isfinite(c).all():
        raise AnalysisError("Lenth's PSE needs at least one effect, all finite")
    if not 0 < alpha < 1:
        raise AnalysisError(f"alpha must be between 0 and 1, got {alpha}")
    m = int(c.size)
    a = np.abs(c)
    s0 = 1.5 * float(np.median(a))
    kept = a[a < 2.5 * s0]
    pse = 1.5 * float(np.median(kept)) if kept.size else 0.0
    if not pse > 0:
        raise AnalysisError("Lenth's PSE is 0: half or more of the effects are exactly zero, "
                            "so none can be judged against the others")
    d = m / 3
    me = float(stats.t.ppf(1 - alpha / 2, d)) * pse
    gamma = (1 + (1 - alpha) ** (1 / m)) / 2
    sme = float(stats.t.ppf(gamma, d)) * pse
    t = c / pse
    t.setflags(write=False)
    return Lenth(alpha=float(alpha), m=m, s0=s0, pse=pse, df=d, me=me, sme=sme, t_ratios=t)


def half_normal_scores(m: int) -> np.ndarray:
    """Half-normal quantiles for the m sorted |effects|, ascending.

    Plotting positions: score_i = Φ⁻¹(0.5 + 0.5 · (i − 0.5) / m), i = 1..m, so the i-th
    smallest |effect| is drawn at the (i − 0.5)/m quantile of |Z|, Z standard normal.
    """
    if isinstance(m, bool) or int(m) != m or m < 1:
        raise AnalysisError(f"the number of effects must be a positive integer, got {m!r}")
    i = np.arange(1, int(m) + 1)
    return stats.norm.ppf(0.5 + 0.5 * (i - 0.5) / int(m))


@dataclass(frozen=True)
class Screening:
    """Effects of a two-level design judged by Lenth's method.

    `effects` has columns term, effect, abs_effect, order, aliases, t_pse (effect / PSE),
    active_me (|effect| > ME) and active_sme (|effect| > SME), in term order.
    """

    response: str
    effects: pd.DataFrame
    lenth: Lenth

    @property
    def active(self) -> list[str]:
        """Terms whose |effect| exceeds the margin of error, largest first."""
        rows = self.effects[self.effects["active_me"]]
        return rows.sort_values("abs_effect", ascending=False, kind="stable")["term"].tolist()


def screening(df: pd.DataFrame, response: str, factors: list[str], alpha: float = 0.05,
              levels: dict[str, list] | None = None, *,
              max_order: int | None = None) -> Screening:
    """`two_level_effects` followed by `lenth` on the effects (see both)."""
    table = two_level_effects(df, response, factors, max_order=max_order, levels=levels)
    result = lenth(table["effect"].to_numpy(), alpha)
    table = table.assign(t_pse=result.t_ratios, active_me=table["abs_effect"] > result.me,
                         active_sme=table["abs_effect"] > result.sme)
    return Screening(response=response, effects=table, lenth=result)


@dataclass(frozen=True)
class Standardized:
    """Effects of a replicated two-level design judged against the pure error.

    `effects` has columns term, effect, abs_effect, order, aliases, t (effect / se), p (two-sided,
    on `df`) and active (|t| > critical), in term order; `mse` and `df` are the pure-error mean
    square and its degrees of freedom (runs − distinct runs), `se` every effect's standard
    error 2·√(MSE / N), `critical` t_{1−α/2, df}."""

    response: str
    effects: pd.DataFrame
    mse: float
    df: int
    se: float
    critical: float
    alpha: float


def standardized_effects(df: pd.DataFrame, response: str, factors: list[str],
                         alpha: float = 0.05, levels: dict[str, list] | None = None
                         ) -> Standardized:
    """`two_level_effects` of a replicated design, each with its t and p against the pure
    error: an effect is mean(+) − mean(−) over N/2 runs each, so its variance is 4σ²/N, and
    σ² is estimated by the within-run-combination mean square. Raises AnalysisError without
    replicates (then Lenth's method, `screening`, applies) or, from two_level_effects, for an
    unbalanced design."""
    table = two_level_effects(df, response, factors, levels=levels)
    data = df.dropna(subset=[response])
    # two_level_effects has checked that every contrast column is balanced, which in a regular
    # two-level design means every run combination is replicated equally often
    cells = data.groupby([data[f].astype(str) for f in factors], observed=True)[response]
    n, pure_df = len(data), int(len(data) - cells.ngroups)
    if pure_df < 1:
        raise AnalysisError("no replicated runs: there is no pure error to standardise the "
                            "effects by (Lenth's method judges them instead)")
    mse = float(((data[response] - cells.transform("mean")) ** 2).sum()) / pure_df
    se = 2 * np.sqrt(mse / n)
    t = table["effect"].to_numpy(float) / se
    critical = float(stats.t.ppf(1 - alpha / 2, pure_df))
    table = table.assign(t=t, p=2 * stats.t.sf(np.abs(t), pure_df), active=np.abs(t) > critical)
    return Standardized(response=response, effects=table, mse=mse, df=pure_df, se=float(se),
                        critical=critical, alpha=float(alpha))


__all__ = ["Lenth", "Screening", "Standardized", "half_normal_scores", "lenth", "screening",
           "standardized_effects", "two_level_effects"]
