"""Figures and tables every model gets through analysis.fit.ModelFit: main effects on the response
scale, comparison intervals, the gain of each level against the control, and — for an
unreplicated two-level design — the Pareto chart and half-normal plot of its effects."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..effects import screening, standardized_effects
from ..errors import AnalysisError
from ..intervals import comparison_intervals
from . import figures, style
from .document import Figure, Paragraph
from .effects_figures import half_normal_plot, pareto_chart
from .formatting import p_value, table


@style.styled
def means_figure(means_by_factor: dict[str, pd.DataFrame], response: str, kind: str,
                 alpha: float):
    """Marginal means with their (1 − alpha) intervals (analysis.fit.MEANS_COLUMNS), one panel
    per factor, shared y axis: the main-effects plot of any model (probabilities for the
    binomial model)."""
    factors = list(means_by_factor)
    nrows, ncols = figures.grid(len(factors), 4)
    fig, axes = style.new_figure(2.3 * ncols + 0.4, 2.2 * nrows, nrows, ncols, sharey=True)
    for ax, factor in zip(axes.flat, factors):
        means = means_by_factor[factor]
        x = np.arange(len(means))
        ax.errorbar(x, means["mean"], yerr=[means["mean"] - means["lower"],
                                            means["upper"] - means["mean"]],
                    color="0", marker="o", ms=4, capsize=3, linewidth=1.2)
        ax.set_xticks(x, means[factor].astype(str), rotation=30 if len(means) > 4 else 0)
        ax.set_xlabel(factor)
        ax.margins(x=0.15)
    for row in axes:
        row[0].set_ylabel(response)
    figures.hide_unused(axes, len(factors))
    fig.suptitle(f"Main effects on {response}: marginal means, {1 - alpha:.0%} CI "
                 f"({kind} model)", fontsize=9)
    figures.layout(fig)
    return fig


@style.styled
def gains_figure(gains: dict[str, pd.DataFrame], response: str):
    """Bars of each level's gain in percent against its factor's control, with the interval."""
    nrows, ncols = figures.grid(len(gains), 4)
    fig, axes = style.new_figure(2.3 * ncols + 0.4, 2.2 * nrows, nrows, ncols, sharey=True)
    for ax, (factor, frame) in zip(axes.flat, gains.items()):
        x = np.arange(len(frame))
        gain = frame["gain_pct"].to_numpy(float)
        spread = np.array([gain - frame["lower_pct"], frame["upper_pct"] - gain], float)
        ax.bar(x, np.nan_to_num(gain), color="0.6", edgecolor="0", linewidth=0.5)
        if np.isfinite(spread).any():
            ax.errorbar(x, gain, yerr=np.nan_to_num(spread), fmt="none", ecolor="0", capsize=3)
        ax.axhline(0, color="0", linewidth=0.8)
        ax.set_xticks(x, frame["level"].astype(str), rotation=30 if len(frame) > 4 else 0)
        ax.set_xlabel(f"{factor} (vs {frame['control'].iloc[0]})" if len(frame) else factor)
    for row in axes:
        row[0].set_ylabel(f"gain in {response}, %")
    figures.hide_unused(axes, len(gains))
    fig.suptitle(f"Gain of each level against the control, {response}", fontsize=9)
    figures.layout(fig)
    return fig


def gain_blocks(analysed, alpha: float, *, figure: bool = True) -> list:
    """The gain table and (with `figure`) bar chart of a response (nothing for a constant
    one)."""
    found = {f: g for f, g in analysed.gains.items() if len(g)}
    if not found:
        return []
    frame = pd.concat([g.assign(factor=f) for f, g in found.items()], ignore_index=True)
    shown = frame[["factor", "level", "control", "mean", "control_mean", "gain_pct",
                   "lower_pct", "upper_pct", "p"]]
    scale = analysed.fit.comparison_scale
    interval = ("no interval: the comparisons are of aligned ranks" if scale == "rank" else
                f"{1 - alpha:.0%} interval from the model's comparison with the control, "
                "the control's mean held at its estimate")
    chart = [Figure(style.to_png(gains_figure(found, analysed.response)),
                    f"Gain of each level against its control, in percent of the control's "
                    f"marginal mean of {analysed.response}.",
                    f"gains on {analysed.response}")] if figure else []
    return chart + [
            table(shown, f"Gains against the control ({interval}).",
                  marked=(shown["p"].fillna(1.0) < alpha).tolist(), formats={"p": p_value},
                  rename={"gain_pct": "gain %", "lower_pct": "lower %", "upper_pct": "upper %",
                          "control_mean": "control mean"})]


@dataclass
class LevelIntervals:
    """What figures.multcompare_intervals draws of one factor: `means` (group, the factor's
    column, mean, low, high), the model's `comparisons` (group1, group2, significant), its
    `ctype`."""

    means: pd.DataFrame
    comparisons: pd.DataFrame
    ctype: str


def level_intervals(analysed) -> dict[str, LevelIntervals]:
    """factor → its comparison intervals, for the factors whose model gives them
    (analysis.intervals: not ART's ranks, not comparisons with a control only)."""
    found = {}
    for factor, comparison in analysed.comparisons.items():
        means = analysed.means.get(factor)
        if means is None:
            continue
        bounds = comparison_intervals(means, comparison.comparisons,
                                      analysed.fit.comparison_scale)
        if bounds is not None:
            frame = bounds.assign(**{factor: means[factor].astype(str).to_numpy()})
            found[factor] = LevelIntervals(frame, comparison.comparisons, comparison.ctype)
    return found


def comparison_block(analysed, goal) -> Figure | None:
    """The comparison-interval chart of a model other than anovan (None where it has none)."""
    found = level_intervals(analysed)
    if not found:
        return None
    chart = figures.multcompare_intervals(found, analysed.response, goal)
    return Figure(style.to_png(chart), "Comparison intervals of the marginal means on the "
                  "response scale, from the model's own pairwise comparisons: intervals that do "
                  "not overlap differ significantly (exactly when every pair's standard error "
                  "is the same); dark grey levels are tied with the best.",
                  f"multiple comparison of {analysed.response}")


def main_effects_block(analysed, alpha: float) -> Figure:
    fig = means_figure(analysed.means, analysed.response, analysed.kind, alpha)
    return Figure(style.to_png(fig), f"Main effects: marginal means on the response scale with "
                                     f"{1 - alpha:.0%} confidence intervals.",
                  f"main effects on {analysed.response}")


def _two_level(rows: pd.DataFrame, factors: list[str]) -> bool:
    return all(rows[f].nunique() == 2 for f in factors)


def screening_blocks(rows: pd.DataFrame, analysed, levels: dict | None) -> list:
    """Pareto chart and half-normal plot of a regular two-level design's effects: judged by
    Lenth's PSE when the fit left no error df, standardised by the pure error when the runs
    are replicated; nothing for other designs."""
    fit = analysed.fit
    if fit.kind != "anovan" or analysed.constant or not _two_level(rows, list(fit.factors)):
        return []
    try:
        if fit.df_error > 0:
            result = standardized_effects(rows, analysed.response, list(fit.factors),
                                          levels=levels)
            caption = (f"Effects standardised by the pure error (MSE {result.mse:.4g} on "
                       f"{result.df} df, SE of an effect {result.se:.4g}): bars beyond "
                       f"t = {result.critical:.4g} are dark.")
        else:
            result = screening(rows, analysed.response, list(fit.factors), levels=levels)
            lenth = result.lenth
            caption = (f"Lenth's PSE {lenth.pse:.4g}, margin of error {lenth.me:.4g}, "
                       f"simultaneous margin {lenth.sme:.4g} ({lenth.df:.3g} df): effects "
                       "beyond the margin are dark.")
    except AnalysisError as error:
        return [Paragraph(f"No effect screening: {error}.", "note")] if fit.df_error == 0 else []
    return [Figure(style.to_png(pareto_chart(result)), "Pareto chart of the effects. " + caption,
                   f"Pareto chart of {analysed.response}"),
            Figure(style.to_png(half_normal_plot(result)), "Half-normal plot of the effects: "
                   "active effects leave the line through the origin.",
                   f"half-normal plot of {analysed.response}")]
