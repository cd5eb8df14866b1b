"""Report subsections of the models other than anovan — binomial, mixed, ART — and of a
constant response; each starts with the line saying which model answered and why."""

from __future__ import annotations

import pandas as pd

from doe.core.responses import RESPONSES

from .document import Paragraph, Section
from .formatting import p_value, table
from .compare import goal_of
from .model_figures import comparison_block, gain_blocks, main_effects_block

DDF_WORDS = {"satterthwaite": "Satterthwaite", "kenward-roger": "Kenward–Roger"}
GENERALISE = "Conclusions about methods now generalise to new sets."


def model_line(analysed) -> Paragraph:
    """Which model answered for this response, and why (one line)."""
    choice = analysed.choice
    return Paragraph(f"Model: {choice.reason}." if choice else "Model: anovan.", "lead")


def _significant(frame: pd.DataFrame, alpha: float) -> list[bool]:
    return (frame["p"].fillna(1.0) < alpha).tolist()


def _binomial_blocks(analysed, alpha: float) -> list:
    fit = analysed.glm
    shown = [c for c in ("source", "lr_chisq", "df", "F", "p", "singular") if c in fit.table
             and (c != "F" or fit.table["F"].notna().any())]
    blocks = [table(fit.table[shown], f"Analysis of deviance ({fit.family}, {fit.method} fit, "
                    f"type {'III' if fit.sstype == 3 else 'II'} likelihood-ratio tests): "
                    f"{fit.formula}, n = {fit.n}; residual deviance {fit.deviance:.4g} on "
                    f"{fit.df_resid} df, dispersion {fit.dispersion:.3g}.",
                    marked=_significant(fit.table, alpha), formats={"p": p_value},
                    rename={"lr_chisq": "LR χ²", "p": "Pr(>χ²)" if "F" not in shown else "Pr(>F)"})]
    blocks += [Paragraph(note, "note") for note in fit.notes]
    for factor, comparison in analysed.comparisons.items():
        means = comparison.means[["group", "prob", "se", "lower", "upper"]]
        blocks.append(table(means, f"{factor}: marginal means on the probability scale with "
                            f"{1 - alpha:.0%} confidence intervals."))
        pairs = comparison.comparisons[["group1", "group2", "odds_ratio", "lower", "upper", "p"]]
        blocks.append(table(pairs, f"{factor}: pairwise odds ratios, {comparison.ctype}-adjusted.",
                            marked=_significant(pairs, alpha), formats={"p": p_value}))
    return blocks


def _mixed_blocks(analysed, alpha: float) -> list:
    fit = analysed.mixed
    shown = ["source", "sum_sq", "mean_sq", "num_df", "den_df", "F", "p"]
    blocks = [Paragraph(GENERALISE),
              table(fit.table[shown], f"Mixed-model F tests (REML, {DDF_WORDS[fit.ddf]} denominator "
                    f"df, type {'III' if fit.sstype == 3 else 'II'}): {fit.formula}, n = {fit.n}.",
                    marked=_significant(fit.table, alpha), formats={"p": p_value},
                    rename={"sum_sq": "Sum Sq.", "mean_sq": "Mean Sq.", "p": "Pr(>F)"}),
              table(fit.variance_components, "Variance components (REML).")]
    blocks += [Paragraph(note, "note") for note in fit.warnings]
    for factor, comparison in analysed.comparisons.items():
        pairs = comparison.comparisons[["group1", "group2", "diff", "df", "lower", "upper", "p"]]
        blocks.append(table(pairs, f"{factor}: {comparison.ctype}-adjusted differences of marginal means "
                            f"({DDF_WORDS[fit.ddf]} df per contrast).",
                            marked=_significant(pairs, alpha), formats={"p": p_value}))
    return blocks


def _art_blocks(analysed, alpha: float) -> list:
    fit = analysed.art
    blocks = [table(fit.table, "Aligned rank transform ANOVA (one refit per term, only that "
                    "term's row reported).", marked=_significant(fit.table, alpha),
                    formats={"p": p_value})]
    blocks += [Paragraph(note, "note") for note in fit.warnings]
    for factor, contrasts in analysed.comparisons.items():
        pairs = contrasts.comparisons[["group1", "group2", "diff", "df", "t", "p"]]
        blocks.append(table(pairs, f"{factor}: ART-C contrasts of aligned ranks, "
                            f"{contrasts.ctype}-adjusted.",
                            marked=_significant(pairs, alpha), formats={"p": p_value}))
    return blocks


BLOCKS = {"binomial": _binomial_blocks, "mixed": _mixed_blocks, "art": _art_blocks}


def model_section(anchor: str, analysed, alpha: float, *, detail: str = "full",
                  goals: dict | None = None) -> Section:
    """The subsection of a response fitted by a model other than anovan, or a constant one;
    its figures as `detail` asks (analysis.report.response.DETAILS): at "full" main effects,
    comparison intervals and gains, at "standard" the comparison intervals (the main effects
    where the model has none), at "brief" none; `goals`: the selection's, for which level is
    best."""
    response = analysed.response
    section = Section(response, anchor=anchor)
    meaning = RESPONSES.get(response)
    section.add(Paragraph(f"{response}: {meaning}." if meaning else response, "lead"),
                model_line(analysed))
    if analysed.constant:
        return section.add(Paragraph(analysed.constant, "note"))
    section.add(*BLOCKS[analysed.kind](analysed, alpha))
    if detail != "brief":
        intervals = comparison_block(analysed, goal_of(response, goals or {}))
        if detail == "full" or intervals is None:
            section.add(main_effects_block(analysed, alpha))
        section.add(intervals)
    return section.add(*gain_blocks(analysed, alpha, figure=detail == "full"))

