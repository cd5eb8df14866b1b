"""Screening figures of a two-level design: a Pareto chart of the effects and a half-normal
plot, drawn under the report style (greyscale-safe) — judged by Lenth's method without
replicates (`analysis.effects.Screening`), or standardised by the pure error with them
(`analysis.effects.Standardized`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..effects import Screening, Standardized, half_normal_scores
from . import style

ACTIVE, INACTIVE = "0.35", "0.85"  # bar greys: beyond the margin of error or not


@dataclass
class Judged:
    """What both charts draw of either kind of result: per effect the bar's value and whether
    it is active; the reference lines (value, line style, width, label); the half-normal
    line's slope (the effects' standard error, or Lenth's PSE)."""

    response: str
    table: pd.DataFrame  # term, effect, abs_effect, value, active — sorted by abs_effect
    lines: list[tuple[float, str, float, str]]
    legend: str
    value_label: str
    slope: float
    slope_label: str


def judged(result: Screening | Standardized) -> Judged:
    if isinstance(result, Standardized):
        table = result.effects.assign(value=result.effects["t"].abs(),
                                      active=result.effects["active"])
        return Judged(result.response, table.sort_values("abs_effect", kind="stable"),
                      [(result.critical, "--", 0.9, f"t = {result.critical:.4g}")],
                      f"pure error, {result.df} df, α = {result.alpha:g}",
                      f"|standardised effect| (t) on {result.response}", result.se,
                      f"slope SE = {result.se:.4g}")
    lenth = result.lenth
    table = result.effects.assign(value=result.effects["abs_effect"],
                                  active=result.effects["active_me"])
    return Judged(result.response, table.sort_values("abs_effect", kind="stable"),
                  [(lenth.me, "--", 0.9, f"ME = {lenth.me:.4g}"),
                   (lenth.sme, ":", 1.1, f"SME = {lenth.sme:.4g}")],
                  f"Lenth, α = {lenth.alpha:g}, PSE = {lenth.pse:.4g}",
                  f"|effect| on {result.response}", lenth.pse, f"slope PSE = {lenth.pse:.4g}")


def _title(response: str, title: str | None, what: str) -> str:
    return title if title is not None else f"{what} of the effects on {response}"


@style.styled
def pareto_chart(result: Screening | Standardized, title: str | None = None):
    """Horizontal bars, largest on top: |effect| with Lenth's ME and SME as vertical lines, or
    |t| with the critical t. Active bars are dark grey; the labels show the term and its sign,
    e.g. 'A*C (−)'."""
    chart = judged(result)
    table = chart.table.sort_values("value", kind="stable")
    m = len(table)
    fig, axes = style.new_figure(5.2, min(9.0, 1.0 + 0.22 * m))
    ax = axes[0, 0]
    y = np.arange(m)
    colours = [ACTIVE if a else INACTIVE for a in table["active"]]
    ax.barh(y, table["value"], color=colours, edgecolor="0", linewidth=0.5, height=0.7)
    labels = [f"{t} ({'+' if e >= 0 else '−'})" for t, e in zip(table["term"], table["effect"])]
    ax.set_yticks(y, labels, fontsize=6.5 if m > 20 else 7)
    ax.set_ylim(-0.6, m - 0.4)
    for value, line, width, label in chart.lines:
        ax.axvline(value, color="0", ls=line, lw=width, label=label)
    ax.set_xlim(0, 1.08 * max(float(table["value"].max()), *(v for v, *_ in chart.lines)))
    ax.grid(axis="y", visible=False)
    ax.set_axisbelow(True)
    ax.set_xlabel(chart.value_label)
    ax.legend(loc="lower right", title=chart.legend, fontsize=6, title_fontsize=6)
    ax.set_title(_title(chart.response, title, "Pareto chart"))
    fig.subplots_adjust(left=0.2)
    return fig


@style.styled
def half_normal_plot(result: Screening | Standardized, title: str | None = None, *,
                     label_at_most: int = 8):
    """Sorted |effect| against half-normal scores (Φ⁻¹(0.5 + 0.5·(i − 0.5)/m)), with the line
    through the origin whose slope is the effects' standard error (Lenth's PSE without
    replicates), where inactive effects should lie.

    Labelled: the active effects, at least the three largest, at most `label_at_most`."""
    chart = judged(result)
    table = chart.table
    m = len(table)
    z = half_normal_scores(m)
    a = table["abs_effect"].to_numpy(float)
    fig, axes = style.new_figure(4.6, 3.6)
    ax = axes[0, 0]
    ax.plot(z, a, "o", color="0.2", ms=4, mfc="none", label="effects")
    top = z[-1] * 1.08
    ax.plot([0, top], [0, chart.slope * top], color="0", ls="--", lw=0.8,
            label=chart.slope_label)
    n_label = min(m, label_at_most, max(3, int(table["active"].sum())))
    for zi, ai, term in zip(z[m - n_label:], a[m - n_label:], table["term"].iloc[m - n_label:]):
        ax.annotate(term, (zi, ai), xytext=(-4, 0), textcoords="offset points", ha="right",
                    va="center", fontsize=6.5)
    ax.set_xlim(0, top)
    ax.set_ylim(0, 1.08 * max(float(a.max()), chart.slope * top))
    ax.set_xlabel("half-normal score")
    ax.set_ylabel(f"|effect| on {chart.response}")
    ax.legend(loc="upper left", fontsize=6)
    ax.set_title(_title(chart.response, title, "Half-normal plot"))
    return fig
