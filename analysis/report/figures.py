"""The report's figures, each a function from tidy data to a matplotlib Figure.

Every function is drawn under the report style (greyscale-safe: markers, line styles and hatches
tell series apart). None of them raise on missing values: a NaN mean is simply not drawn.
"""

from __future__ import annotations

import itertools
import math

import matplotlib
import numpy as np
import pandas as pd
from matplotlib.collections import PolyCollection
from matplotlib.patches import Patch
from scipy import stats
from statsmodels.graphics.factorplots import interaction_plot

from . import style
from .compare import best_level, differs_from


def grid(n: int, ncols: int) -> tuple[int, int]:
    ncols = max(1, min(ncols, n))
    return math.ceil(n / ncols), ncols


def layout(fig) -> None:
    """Fixed spacing instead of tight_layout (it costs a full draw per figure); `style.to_png`
    cuts the PNG to its content anyway, so generous margins cost nothing."""
    fig.subplots_adjust(wspace=0.45, hspace=0.6)


def hide_unused(axes, used: int) -> None:
    for ax in axes.flat[used:]:
        ax.set_visible(False)


@style.styled
def main_effects(comparisons: dict, response: str, df_error: int):
    """Marginal mean of each factor level with its 95 % confidence interval, one panel per
    factor, on a shared y axis so effect sizes compare at a glance."""
    nrows, ncols = grid(len(comparisons), 4)
    fig, axes = style.new_figure(2.3 * ncols + 0.4, 2.2 * nrows, nrows, ncols, sharey=True)
    t = stats.t.ppf(0.975, df_error) if df_error > 0 else np.nan
    for ax, (factor, comparison) in zip(axes.flat, comparisons.items()):
        means = comparison.means
        x = np.arange(len(means))
        ax.errorbar(x, means["mean"], yerr=t * means["se"], color="0", marker="o", ms=4,
                    capsize=3, linewidth=1.2)
        ax.set_xticks(x, means[factor].astype(str), rotation=30 if len(means) > 4 else 0)
        ax.set_xlabel(factor)
        ax.margins(x=0.15)
    for row in axes:
        row[0].set_ylabel(response)
    hide_unused(axes, len(comparisons))
    fig.suptitle(f"Main effects on {response}: marginal means, 95 % CI", fontsize=9)
    layout(fig)
    return fig


def interval_bounds(means: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """Each level's comparison interval: `low`/`high` where a model gives them (they need not
    be symmetric: probabilities of a logistic model), else mean ± halfwidth (anovan)."""
    if "low" in means:
        return means["low"].to_numpy(float), means["high"].to_numpy(float)
    centre, width = means["mean"].to_numpy(float), means["halfwidth"].to_numpy(float)
    return centre - width, centre + width


def _interval_panel(ax, comparison, factor: str, goal) -> None:
    means = comparison.means
    best = best_level(means, goal)
    differs = differs_from(comparison, best) if best is not None else [False] * len(means)
    y = np.arange(len(means))[::-1]
    lows, highs = interval_bounds(means)
    for i, row in enumerate(means.itertuples()):
        if i == best:
            look = dict(color=style.BEST, lw=2.6, marker="s", ms=6, ls="-")
        elif differs[i]:
            look = dict(color=style.DIFFERENT, lw=1.3, marker="x", ms=5, ls="--")
        else:
            look = dict(color=style.TIED, lw=1.6, marker="o", ms=4, ls="-", mfc="white")
        ax.plot([lows[i], highs[i]], [y[i]] * 2,
                **{k: v for k, v in look.items() if k not in ("marker", "ms", "mfc")})
        ax.plot([row.mean], [y[i]], **{k: v for k, v in look.items() if k not in ("lw", "ls")})
    if best is not None and np.isfinite(lows[best]) and np.isfinite(highs[best]):
        for edge in (lows[best], highs[best]):
            ax.axvline(edge, color="0.5", lw=0.7, ls=":")
    ax.set_yticks(y, means[factor].astype(str))
    ax.set_ylabel(factor)
    ax.margins(y=0.2)


@style.styled
def multcompare_intervals(comparisons: dict, response: str, goal):
    """MATLAB-multcompare-style panels: a mean and comparison interval per level; the best level
    thick black, levels tied with it dark grey, significantly different ones light grey dashed.
    Two intervals that do not overlap differ significantly. Each factor gets its own x range
    (a large effect of one factor would otherwise shrink every other interval to a dot)."""
    sizes = [len(c.means) for c in comparisons.values()]
    fig, axes = style.new_figure(6.4, 0.35 * sum(sizes) + 0.7 * len(sizes) + 0.4,
                                 len(sizes), 1,
                                 gridspec_kw={"height_ratios": [s + 1 for s in sizes]})
    for ax, (factor, comparison) in zip(axes.flat, comparisons.items()):
        _interval_panel(ax, comparison, factor, goal)
    axes.flat[-1].set_xlabel(response)
    ctype = next(iter(comparisons.values())).ctype
    fig.suptitle(f"Comparison intervals of {response} ({ctype}); best level in bold",
                 fontsize=9)
    layout(fig)
    return fig


def _interaction_panel(ax, rows: pd.DataFrame, a: str, b: str, response: str, levels: dict):
    """statsmodels' interaction plot, with levels coded so they keep their declared order."""
    x_levels = [lv for lv in levels[a] if lv in set(rows[a])]
    t_levels = [lv for lv in levels[b] if lv in set(rows[b])]
    x = rows[a].map({lv: i for i, lv in enumerate(x_levels)}).to_numpy()
    trace = rows[b].map({lv: i for i, lv in enumerate(t_levels)}).to_numpy()
    looks = style.series_styles(len(t_levels))
    with matplotlib.rc_context({"legend.fontsize": 6, "legend.title_fontsize": 6}):
        interaction_plot(x, trace, rows[response].to_numpy(float), ax=ax,
                         colors=[s["color"] for s in looks], markers=[s["marker"] for s in looks],
                         linestyles=[s["linestyle"] for s in looks], ms=4, lw=1.1,
                         legendtitle=b, legendloc="best")
    ax.set_xticks(range(len(x_levels)), x_levels, rotation=30 if len(x_levels) > 4 else 0)
    legend = ax.get_legend()
    # statsmodels names the traces by their codes: the level names instead (relabelling the
    # legend it drew, rather than drawing a second one, saves a legend per panel)
    for text, name in zip(legend.get_texts() if legend else [], t_levels):
        text.set_text(name)
    ax.set_xlabel(a)
    ax.set_ylabel(f"mean {response}")
    ax.margins(x=0.1)


@style.styled
def interactions(rows: pd.DataFrame, factors: list[str], response: str, levels: dict):
    """One interaction plot per pair of factors (mean of the runs per pair of levels); the
    factor with more levels goes on the x axis. None when fewer than two factors."""
    pairs = list(itertools.combinations(factors, 2))
    data = rows.dropna(subset=[response])
    if not pairs or data.empty:
        return None
    nrows, ncols = grid(len(pairs), 3)
    fig, axes = style.new_figure(2.6 * ncols + 0.3, 2.4 * nrows, nrows, ncols)
    for ax, (a, b) in zip(axes.flat, pairs):
        if len(levels[b]) > len(levels[a]):
            a, b = b, a
        _interaction_panel(ax, data, a, b, response, levels)
    hide_unused(axes, len(pairs))
    fig.suptitle(f"Interaction plots of {response}", fontsize=9)
    layout(fig)
    return fig


HATCHED_BARS = 24  # above this many bars a chart's sets differ by grey level only


def _bar_set(ax, x, heights, errors, width, j: int, name: str, hatched: bool = True):
    """One set's bars as a single collection: a report has hundreds of bars, and one artist per
    bar (ax.bar) makes drawing them the slowest part of the whole report. Hatching is for
    charts of few bars: in one of hundreds a bar is too narrow to show a pattern, and filling
    them doubled the chart's drawing time."""
    keep = np.isfinite(heights)
    left, h = x[keep] - width / 2, heights[keep]
    verts = [[(a, 0), (a, b), (a + width, b), (a + width, 0)] for a, b in zip(left, h)]
    face = style.BAR_GREYS[j % len(style.BAR_GREYS)]
    hatch = style.HATCHES[j % len(style.HATCHES)] if hatched else ""
    ax.add_collection(PolyCollection(verts, facecolors=face, edgecolors="0", linewidths=0.5,
                                     hatch=hatch or None))
    ax.errorbar(x[keep], h, yerr=np.nan_to_num(errors[keep]), fmt="none", ecolor="0",
                elinewidth=0.6, capsize=1.5)
    return Patch(facecolor=face, edgecolor="0", hatch=hatch or None, label=name)


def _upright_label_room(labels: list[str], fontsize: float) -> float:
    """Roughly how far (inches) the longest of `labels` reaches when set vertically (a
    character is about 0.6 em wide): room for it below the chart, so that `style.to_png` finds
    the whole chart on its canvas instead of drawing it twice more to measure it."""
    return max(map(len, labels), default=0) * 0.6 * fontsize / 72


@style.styled
def grouped_bars(summary: pd.DataFrame, response: str, set_names: list[str]):
    """Mean response of every configuration (x), one bar per image set (hatched and shaded
    differently), with the standard deviation over replicates as a whisker.

    `summary` has columns `configuration`, `set`, `mean`, `std` (configurations in order)."""
    configs = list(dict.fromkeys(summary["configuration"]))
    x, width = np.arange(len(configs), dtype=float), 0.8 / len(set_names)
    crowded = len(configs) > 24
    label_size = 5 if len(configs) > 48 else 6.5
    below = style.SPARE + (_upright_label_room(configs, label_size) if crowded else 0.0)
    fig, axes = style.new_figure(min(16.0, max(6.0, 0.16 * len(configs) * len(set_names) + 1.5)),
                                 3.4, below=below)
    ax = axes[0, 0]
    handles = []
    for j, name in enumerate(set_names):
        part = summary[summary["set"] == name].set_index("configuration").reindex(configs)
        offset = (j - (len(set_names) - 1) / 2) * width
        handles.append(_bar_set(ax, x + offset, part["mean"].to_numpy(float),
                                part["std"].to_numpy(float), width, j, name,
                                len(configs) * len(set_names) <= HATCHED_BARS
                                or len(set_names) > len(style.BAR_GREYS)))
    ax.set_xticks(x, configs, rotation=90 if crowded else 40, ha="center" if crowded else "right",
                  fontsize=label_size)
    ax.set_ylabel(response)
    ax.set_xlim(-0.6, len(configs) - 0.4)
    ax.autoscale_view(scalex=False)
    # outside the axes: "best" placement would test every bar and whisker against the box
    ax.legend(handles=handles, title="image set", fontsize=6, title_fontsize=6,
              loc="upper left", bbox_to_anchor=(1.005, 1.0))
    ax.set_title(f"{response} per configuration, grouped by image set")
    layout(fig)
    return fig


@style.styled
def residual_diagnostics(diagnostics, response: str):
    """Normal QQ plot of the standardized residuals and residuals against fitted values."""
    fig, axes = style.new_figure(6.4, 2.6, 1, 2)
    qq, res = diagnostics.qq, diagnostics.residuals
    left, right = axes[0]
    left.plot(qq["theoretical"], qq["sample"], "o", color="0.2", ms=3, mfc="none")
    lim = np.nanmax(np.abs(np.r_[qq["theoretical"], qq["sample"], 1.0]))
    left.plot([-lim, lim], [-lim, lim], color="0", ls="--", lw=0.8)
    left.set_xlabel("normal quantile")
    left.set_ylabel("standardized residual")
    left.set_title("Normal QQ plot")
    right.plot(res["fitted"], res["residual"], "o", color="0.2", ms=3, mfc="none")
    right.axhline(0, color="0", ls="--", lw=0.8)
    right.set_xlabel(f"fitted {response}")
    right.set_ylabel("residual")
    right.set_title("Residuals vs fitted")
    layout(fig)
    return fig


@style.styled
def pose_vs_reprojection(points: pd.DataFrame, x: str, y: str):
    """One point per configuration and set: reprojection error against pose error."""
    fig, axes = style.new_figure(5.2, 3.6)
    ax = axes[0, 0]
    sets = list(dict.fromkeys(points["set"]))
    for name, look in zip(sets, style.series_styles(len(sets))):
        part = points[points["set"] == name]
        ax.plot(part[x], part[y], look["marker"], color=look["color"], mfc="none", ms=5,
                label=name)
    ax.set_xlabel(f"{x} (mean per configuration)")
    ax.set_ylabel(f"{y} (mean per configuration)")
    if len(sets) > 1:
        ax.legend(title="image set", fontsize=6, title_fontsize=6)
    ax.set_title("Pose error against reprojection error")
    layout(fig)
    return fig
