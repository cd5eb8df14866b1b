"""From a ReportInput to everything the writers need: the Document, its tables and best.json.

The expensive pieces (each response of each analysis, the best-configuration search, the
accuracy section) are independent jobs run on every core (see jobs.py), and taken from the
cache where an earlier report computed them from the same inputs (cache.py); the cheap ones
and the stitching happen here. The summary is read from the finished pieces; analyses of one
image set each go to the appendix.
"""

from __future__ import annotations

import itertools
import tempfile
from dataclasses import dataclass

import pandas as pd

from doe.core.best import Best

from .accuracy import accuracy_section
from analysis.shared_values import sharing
from analysis.study import select_rows

from .analyses import analysed_factors, analysis_section, fit_response, responses_of
from .best import best_section, choose
from .cache import frame_digest, job_key
from .design import design_choice_section
from .document import Document, Paragraph
from .final_model import final_model_section
from .final_stereo import final_stereo_section
from .inputs import ReportInput
from .jobs import run_cached
from .overview import design_section
from .sequence import cost_line, precision_notes, sequence_section
from .status import finished_rows, progress, status_section
from .summary import AnalysisOutcome, anchors_of, key_analysis, summary_section
from .surface import surface_choice, surface_section


@dataclass
class Assembled:
    document: Document
    tables: dict[str, pd.DataFrame]  # file stem → table, written as tables/<stem>.csv
    best: Best                      # written as best.json
    reused: int = 0                 # cacheable jobs (fits, the best search) taken from the cache
    computed: int = 0               # cacheable jobs run


def _context(report: ReportInput) -> dict:
    """What every cached job reads of the study besides its own definition and rows."""
    return {"factors": report.factors, "roles": report.roles,
            "selection": report.selection.model_dump(mode="json"),
            "selection_set": sorted(report.selection.model_fields_set)}


# rough relative cost of a job (measured on the demo and reference studies): a fit's is mostly
# its figures, so it follows its detail (analysis.report.response.DETAILS)
FIT_COST = {"full": 10.0, "standard": 4.0, "brief": 1.0}
CHOOSE_COST, ACCURACY_COST = 3.0, 1.0


_NONE = object()  # a missing item of a shorter group


def in_turn(groups: list[list]) -> list:
    """The groups' items, one of each group in turn (a, b, a, b, b for [a, a], [b, b, b]).

    The pool starts jobs of one cost in this order, so the workers fit different analyses at
    a time: a critical value one of them computes is then there for the other (analysis.
    shared_values) when it reaches that analysis, instead of being computed by both at once."""
    rounds = itertools.zip_longest(*groups, fillvalue=_NONE)
    return [item for round_ in rounds for item in round_ if item is not _NONE]


def _calls(report: ReportInput, done: pd.DataFrame, specs, details: list[str]
           ) -> tuple[list, list, list, list]:
    """The jobs, their cache keys, their rough costs (the pool starts the costliest first, so
    the cores stay busy to the end), and the (analysis, response) pairs of the fits, the
    analyses' taken in turn (see `in_turn`)."""
    keys = in_turn([[(i, r) for r in responses_of(spec, done)[0]]
                    for i, spec in enumerate(specs)])
    context = _context(report)
    calls = [(choose, (report, done))]
    cache_keys = [job_key("choose", context, [s.model_dump(mode="json") for s in specs],
                          frame_digest(done))]
    costs = [CHOOSE_COST]
    rows = {}
    for i, response in keys:
        spec = specs[i]
        if i not in rows:
            rows[i] = frame_digest(select_rows(done, spec.where, spec.exclude))
        detail = details[i]
        calls.append((fit_response, (report, done, i + 1, spec, response, detail)))
        cache_keys.append(job_key("fit", context, i + 1, spec.model_dump(mode="json"),
                                  response, detail, rows[i]))
        costs.append(FIT_COST[detail])
    calls.append((accuracy_section, (done, report)))
    cache_keys.append(None)  # cheap, and it reads the whole table
    costs.append(ACCURACY_COST)
    return calls, cache_keys, costs, keys


def _one_set(spec, report: ReportInput) -> bool:
    """An analysis of one image set: its rows pinned to one level of the set factor."""
    set_factor = report.set_factor
    if not set_factor or set_factor in analysed_factors(spec, report) + list(spec.random or []):
        return False
    chosen = (spec.where or {}).get(set_factor)
    return isinstance(chosen, list) and len(chosen) == 1 or isinstance(chosen, (str, int))


def details(report: ReportInput, specs) -> list[str]:
    """Each analysis' figures (analysis.report.response.DETAILS) by its place: "full" for the
    key analysis, "brief" for one of a single image set (the appendix holds these), else
    "standard"."""
    key = key_analysis(report, specs)
    return ["full" if spec.name == key else "brief" if _one_set(spec, report) else "standard"
            for spec in specs]


def assemble(report: ReportInput, jobs: int | None = None, cache=None) -> Assembled:
    """`cache`: an analysis.report.cache.ResultCache to reuse earlier fits from (None: none)."""
    tables: dict[str, pd.DataFrame] = {}
    done = finished_rows(report.table)
    specs = report.declared_analyses()
    placed = details(report, specs)
    calls, cache_keys, costs, keys = _calls(report, done, specs, placed)
    hits = cache.hits if cache is not None else 0
    with tempfile.TemporaryDirectory(prefix="doe-report-values-") as folder, sharing(folder):
        results = run_cached(calls, cache_keys, jobs, cache, costs)
    reused = (cache.hits - hits) if cache is not None else 0
    (best, notes), fits, (accuracy, points) = results[0], results[1:-1], results[-1]
    factors = [f for f in report.factors if f in report.table.columns]
    notes = notes + precision_notes(report, best)
    sections = [design_section(report, tables), design_choice_section(report),
                sequence_section(report), status_section(report.table, factors, tables)]
    appendix, analysed = [], []
    for i, spec in enumerate(specs):
        outcomes = {r: fit for (j, r), fit in zip(keys, fits) if j == i}
        analysed.append(AnalysisOutcome(i + 1, spec, outcomes))
        section = analysis_section(i + 1, spec, report, outcomes, responses_of(spec, done)[1],
                                   tables)
        (appendix if placed[i] == "brief" else sections).append(section)
    sections.append(surface_section(report))
    sections.append(best_section(best, notes, tables, surface_choice(report, best)
                                 + [Paragraph(line) for line in cost_line(report, best)]))
    if accuracy is not None:
        sections.append(accuracy)
        if points is not None:
            tables["accuracy"] = points
    sections.append(final_model_section(report.output))
    sections.append(final_stereo_section(report.output))
    sections = [s for s in sections if s is not None]
    state = progress(report.table)
    banner = None if state.finished else f"Study in progress: {state.sentence()}"
    subtitle = f"Design-of-Experiments report — {state.done} of {state.total} runs finished"
    summary = summary_section(report, best, notes, analysed, anchors_of(sections + appendix))
    document = Document(f"Study {report.name}", subtitle, banner, sections, summary, appendix)
    cacheable = sum(key is not None for key in cache_keys)
    return Assembled(document, tables, best, reused, cacheable - reused)
