"""One report section per declared analysis, one subsection per response.

A response that cannot be analysed (no column yet, too few rows, a singular model) becomes a
plain-word note in its subsection; nothing here lets an analysis problem stop the report.
"""

from __future__ import annotations

import pandas as pd

from analysis.errors import AnalysisError
from analysis.study import AnalysisResult, apply_failures, run_analysis, select_rows
from doe.core.responses import response as response_info

from .document import Paragraph, Section
from .inputs import ReportInput, table_default_responses
from .models import model_section
from .response import analysis_anchor, response_section, slug


def _settings(spec, factors, responses, n_rows) -> str:
    subset = []
    for rule, mapping in (("only", spec.where), ("without", spec.exclude)):
        for factor, values in (mapping or {}).items():
            values = values if isinstance(values, list) else [values]
            subset.append(f"{rule} {factor} = {' or '.join(map(str, values))}")
    return (f"Factors {', '.join(factors)}; responses {', '.join(responses)}; model {spec.model}, "
            f"type {spec.sstype} sums of squares, {spec.ctype} comparisons at alpha = {spec.alpha}; "
            f"failed runs: {spec.failed}; rows: {', '.join(subset) or 'all finished runs'} "
            f"({n_rows} used)." + _model_settings(spec))


def _model_settings(spec) -> str:
    if spec.family == "gaussian" and not spec.random:
        return ""
    random = f"; random blocks {', '.join(spec.random)}" if spec.random else ""
    return f" Family {spec.family}{random}."


def _note_only(title: str, anchor: str, text: str) -> Section:
    return Section(title, anchor=anchor).add(Paragraph(text, "note"))


def _spread_warnings(result, present) -> tuple[dict, list[str]]:
    """Per-response 'not analysed' notes, and the notes that concern the whole analysis (those
    on an analysed response are shown in its own subsection)."""
    own = {r: [] for r in present}
    general = []
    for warning in result.warnings:
        if not warning.analysed and warning.response in own:
            own[warning.response].append(warning.text.split(": ", 1)[1])
        elif warning.response is None and warning.text not in general:
            general.append(warning.text)
    return own, general


def analysed_factors(spec, report: ReportInput) -> list[str]:
    """The analysis' fixed factors (its random blocks are not among them)."""
    return [f for f in (spec.factors or report.factors) if f not in (spec.random or [])]


def fit_response(report: ReportInput, done: pd.DataFrame, number_: int, spec, response: str,
                 detail: str = "full"):
    """The job for one response of one analysis: its fit and its report subsection, with the
    figures `detail` asks for (analysis.report.response.DETAILS).

    Returns (AnalysisResult, Section or None), or (error text, None) when the analysis as a
    whole cannot run (e.g. no factor has two levels in the selected rows)."""
    factors = analysed_factors(spec, report)
    levels = {f: report.factors.get(f) for f in factors}
    try:
        result = run_analysis(done, factors=factors, responses=[response], where=spec.where,
                              exclude=spec.exclude, model=spec.model, sstype=spec.sstype,
                              ctype=spec.ctype, alpha=spec.alpha, failed=spec.failed,
                              levels=levels, family=spec.family, random=spec.random,
                              random_interactions=spec.random_interactions,
                              control=spec.control, ddf=spec.ddf)
    except AnalysisError as error:
        return str(error), None
    if response not in result.results:
        return result, None
    analysed = result.results[response]
    anchor = analysis_anchor(number_, response)
    if analysed.kind != "anovan" or analysed.constant:
        return result, model_section(anchor, analysed, spec.alpha, detail=detail,
                                     goals=report.selection.goals)
    rows = apply_failures(select_rows(done, spec.where, spec.exclude), [response], spec.failed)
    return result, response_section(anchor, analysed, rows, spec, report, detail=detail)


def _default_responses(spec, done: pd.DataFrame) -> list[str]:
    """Without `responses:`: the defaults, plus pose accuracy where the table has ground-truth
    results; a binomial family takes only the count responses among them."""
    responses = table_default_responses(done)
    if spec.family in ("binomial", "quasibinomial"):
        responses = [r for r in responses if response_info(r).is_count]
    return responses


def responses_of(spec, done: pd.DataFrame) -> tuple[list[str], list[str]]:
    """The analysis' responses that are columns of the table, and those that are not (yet)."""
    responses = list(spec.responses or _default_responses(spec, done))
    present = [r for r in responses if r in done.columns]
    return present, [r for r in responses if r not in done.columns]


def _merge(outcomes: dict, spec, factors) -> AnalysisResult | str:
    """One AnalysisResult from the per-response ones (or the error that stopped them all)."""
    results = [r for r, _ in outcomes.values() if isinstance(r, AnalysisResult)]
    if not results:
        return next(iter(outcomes.values()))[0] if outcomes else "no response to analyse"
    merged = AnalysisResult(factors, list(outcomes), spec.model, spec.sstype, spec.ctype,
                            spec.alpha, results[0].n_rows)
    for result in results:
        merged.results.update(result.results)
        merged.warnings += [w for w in result.warnings if w not in merged.warnings]
    return merged


def analysis_section(number_: int, spec, report: ReportInput, outcomes: dict, missing: list,
                     tables: dict) -> Section:
    """The section of one analysis from its per-response outcomes (see `fit_response`); its
    tables go into `tables` under a name made from the analysis name."""
    factors = analysed_factors(spec, report)
    section = Section(f"Analysis {number_}: {spec.name}", anchor=analysis_anchor(number_))
    if spec.description:
        section.add(Paragraph(spec.description))
    section.add(*[Paragraph(f"{r}: no results yet (the column is not in the results table).",
                            "note") for r in missing])
    result = _merge(outcomes, spec, factors)
    if isinstance(result, str):
        return section.add(Paragraph(f"This analysis could not be run: {result}.", "note"))
    section.add(Paragraph(_settings(spec, factors, list(outcomes) + missing, result.n_rows),
                          "lead"))
    own, general = _spread_warnings(result, list(outcomes))
    section.add(*[Paragraph(w, "note") for w in general])
    for response, (_, child) in outcomes.items():
        section.children.append(child or _note_only(
            response, analysis_anchor(number_, response),
            f"{response} is not analysed: " + " ".join(own[response] or ["no result."])))
    _collect_tables(tables, f"{number_:02d}_{slug(spec.name)}", result)
    return section


def _collect_tables(tables: dict, prefix: str, result) -> None:
    """The analysis' CSV tables: the anovan ones when it fitted anovan, then those of the other
    models it fitted (deviance, mixed F tests and variance components, ART)."""
    kinds = result.kinds()
    if "anovan" in kinds:
        tables[f"{prefix}_anova"] = result.anova_table()
    tables[f"{prefix}_means"] = result.means_table()
    tables[f"{prefix}_comparisons"] = result.comparisons_table()
    if "anovan" in kinds:
        tables[f"{prefix}_diagnostics"] = result.diagnostics_table()
    tables[f"{prefix}_gains"] = result.gains_table()
    for kind, name in (("binomial", "deviance"), ("mixed", "mixed_anova"), ("art", "art")):
        if kind in kinds:
            tables[f"{prefix}_{name}"] = result.model_table(kind)
    if "mixed" in kinds:
        tables[f"{prefix}_variance_components"] = result.variance_table()
