"""One response's subsection: ANOVA table, main effects, comparison intervals, interactions,
per-set bars and residual diagnostics."""

from __future__ import annotations

import re

import numpy as np
import pandas as pd

from doe.core.responses import RESPONSES
from doe.core.schema import GoalSpec

from . import figures
from .compare import best_level, differs_from, goal_of
from .configurations import SEPARATOR, per_set_summary
from .document import Figure, Paragraph, Section
from .formatting import p_value, table
from .inputs import ReportInput
from .model_figures import gain_blocks, screening_blocks
from .models import model_line
from .style import to_png

ANOVA_SHOWN = ["source", "sum_sq", "df", "mean_sq", "F", "p", "sig", "partial_eta_sq",
               "omega_sq", "singular"]


def analysis_anchor(number: int, response: str | None = None) -> str:
    """The anchor of analysis `number`'s section, or of one response's subsection in it."""
    return f"analysis-{number}" + (f"-{slug(response)}" if response else "")


def slug(text: str) -> str:
    """A file-name-safe form of an analysis name (user text never becomes a path as is)."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-.").lower() or "analysis"


def _anova_table(fit, alpha: float, response: str):
    frame = fit.table.copy()
    frame["sig"] = np.where(frame["p"] < alpha, "*", "")
    marked = (frame["p"] < alpha).tolist()
    frame["singular"] = frame["singular"].map(lambda s: "singular" if s else "")
    caption = (f"ANOVA of {response}: {fit.formula}, n = {fit.n}. "
               f"* marks terms significant at alpha = {alpha}.")
    return table(frame[ANOVA_SHOWN], caption, marked=marked, formats={"p": p_value},
                 rename={"sum_sq": "Sum Sq.", "mean_sq": "Mean Sq.", "p": "Prob>F",
                         "partial_eta_sq": "partial η²", "omega_sq": "ω²"})


def _means_frame(comparisons: dict, goal: GoalSpec) -> pd.DataFrame:
    parts = []
    for factor, comparison in comparisons.items():
        means = comparison.means
        best = best_level(means, goal)
        differs = differs_from(comparison, best) if best is not None else [False] * len(means)
        verdict = ["best" if i == best else "differs" if d else "tied with best"
                   for i, d in enumerate(differs)]
        parts.append(pd.DataFrame({"factor": factor, "level": means[factor].astype(str),
                                   "mean": means["mean"], "se": means["se"],
                                   "halfwidth": means["halfwidth"], "letters": means["letters"],
                                   "vs best": verdict}))
    return pd.concat(parts, ignore_index=True)


def _comparison_blocks(analysed, goal: GoalSpec, figure: bool = True):
    """The comparison-interval chart (with `figure`) and the marginal means with letters."""
    frame = _means_frame(analysed.comparisons, goal)
    best = frame[frame["vs best"] == "best"]
    summary = (f"Best levels ({goal.goal} is better) — "
               + ("; ".join(f"{r.factor}: {r.level}" for r in best.itertuples())
                  or "none estimable") + ".")
    means = table(frame, "Marginal means: levels sharing a letter do not differ significantly."
                  + ("" if figure else " " + summary),
                  marked=(frame["vs best"] == "best").tolist())
    if not figure:
        return [means]
    chart = figures.multcompare_intervals(analysed.comparisons, analysed.response, goal)
    caption = (f"Comparison intervals of the marginal means. {summary} Intervals that do not "
               "overlap differ significantly; dark grey levels are tied with the best.")
    return [Figure(to_png(chart), caption, f"multiple comparison of {analysed.response}"), means]


def _diagnostic_blocks(analysed, figure: bool = True):
    diag = analysed.diagnostics
    blocks = [Paragraph(note, "note") for note in diag.warnings]
    if len(diag.qq) and figure:
        fig = figures.residual_diagnostics(diag, analysed.response)
        blocks.insert(0, Figure(to_png(fig), f"Residual diagnostics of {analysed.response}.",
                                "residual diagnostics"))
    if len(diag.tests):
        blocks.append(table(diag.tests, "Normality (Shapiro–Wilk) and equal-variance (Levene, "
                                        "Bartlett) tests of the residuals.",
                            formats={"p": p_value}))
    box = diag.boxcox
    if box.get("applicable"):
        blocks.append(Paragraph(f"Box-Cox: λ = {box['lambda']:.2f} (95 % interval "
                                f"{box['ci'][0]:.2f} to {box['ci'][1]:.2f}); nearest transform "
                                f"{box['transform']}" + ("." if box.get("needed") else
                                                         ", so no transform is needed.")))
    return blocks


def _bars_block(rows, response, factors, report: ReportInput):
    summary, sets = per_set_summary(rows, response, factors, report.factors, report.set_factor)
    if summary.empty:
        return None
    fig = figures.grouped_bars(summary, response, sets)
    order = SEPARATOR.join(f for f in factors if f != report.set_factor)
    return Figure(to_png(fig), f"Mean {response} of every configuration ({order or 'all runs'}), "
                               "one bar per image set; whiskers: SD over replicates.",
                  f"bar chart of {response}")


def _interaction_block(rows, response, factors, report: ReportInput):
    fig = figures.interactions(rows, factors, response, report.factors)
    if fig is None:
        return None
    return Figure(to_png(fig), "Interaction plots: mean of the runs for each pair of levels. "
                               "Lines that are not parallel suggest an interaction.",
                  f"interaction plots of {response}")


DETAILS = ("full", "standard", "brief")
"""How many figures a response's subsection draws (every table is in each):

- full (the key analysis, the one the selection uses): all of them;
- standard (the other analyses in the report's body): the comparison intervals (no main
  effects, gain chart, interaction plots, per-configuration bars or residual plots; their
  tables stay). These analyses check the key one's conclusions on other rows or models; the
  comparison-interval chart draws the same marginal means as the main-effects chart, with
  each level's verdict against the best, so the second chart added only a scale shared by
  the factors, and cost a tenth of the demo report's CPU time. A model without comparison intervals (ART's ranks)
  keeps its main-effects chart instead;
- brief (an appendix analysis, one image set's): none — its tables (ANOVA, marginal means with
  letters and each level's verdict against the best, gains, diagnostics) answer the appendix's
  question, whether the key analysis holds set by set, and its figures were most of the
  report's time and pages."""


def response_section(anchor: str, analysed, rows, spec, report: ReportInput, *,
                     detail: str = "full") -> Section:
    """The subsection of an anovan response, with the figures `detail` asks for (DETAILS)."""
    response, fit = analysed.response, analysed.anova
    goal = goal_of(response, report.selection.goals)
    section = Section(f"{response}", anchor=anchor)
    meaning = RESPONSES.get(response)
    section.add(Paragraph(f"{response}: {meaning}." if meaning else response, "lead"))
    if getattr(spec, "family", "gaussian") != "gaussian":
        section.add(model_line(analysed))
    if analysed.recommendation:
        section.add(Paragraph(analysed.recommendation, "note"))
    section.add(_anova_table(fit, spec.alpha, response))
    if len(fit.error_split):
        section.add(table(fit.error_split, "Error split into lack of fit and pure error.",
                          formats={"p": p_value}))
    section.add(*[Paragraph(w, "note") for w in fit.warnings])
    if detail == "full":
        section.add(Figure(to_png(figures.main_effects(analysed.comparisons, response,
                                                       fit.df_error)),
                           "Main effects: population marginal means with 95 % confidence "
                           "intervals.", f"main effects on {response}"))
    section.add(*_comparison_blocks(analysed, goal, figure=detail != "brief"))
    section.add(*gain_blocks(analysed, spec.alpha, figure=detail == "full"))
    section.add(*screening_blocks(rows, analysed, {f: report.factors.get(f)
                                                   for f in fit.factors}))
    if detail == "full":
        section.add(_interaction_block(rows, response, fit.factors, report),
                    _bars_block(rows, response, fit.factors, report))
    section.add(*_diagnostic_blocks(analysed, figure=detail == "full"))
    return section



