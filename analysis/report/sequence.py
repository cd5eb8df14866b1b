"""What the report says of a design's size: the path of a sequential design, and ties that
may come from too few runs rather than from equal levels."""

from __future__ import annotations

import pandas as pd

from doe.core.best import Best
from doe.design.sequential import STOP_REASONS

from .document import Paragraph, Section
from .formatting import table
from .inputs import ReportInput

# A tie is flagged as possibly the design's when its comparisons are this much wider than the
# full grid's would be: a quarter wider intervals is about a third fewer effective runs.
WIDE = 1.25

NOT_STOPPED = "it has not stopped yet: `doe run` goes on from its last round"


def _tied(ties: dict | None) -> str:
    text = "; ".join(f"{f}: {', '.join(t)}" for f, t in (ties or {}).items() if len(t) > 1)
    return text or "none"


def _rounds_frame(report: ReportInput) -> pd.DataFrame:
    rows, before = [], 0
    for r in report.rounds:
        rows.append({"round": r.index, "runs added": r.runs - before, "runs in all": r.runs,
                     "choice": ", ".join(f"{f}={v}" for f, v in (r.choice or {}).items())
                     or "(not analysed yet)", "levels tied with the best": _tied(r.ties)})
        before = r.runs
    return pd.DataFrame(rows)


def sequence_section(report: ReportInput) -> Section | None:
    """The rounds of a sequential design: runs per round, the choice and tie sets after each,
    and why it stopped; None for other designs."""
    if not report.rounds:
        return None
    last = report.rounds[-1]
    section = Section("Sequential design", anchor="sequence")
    stop = ("it stopped because " + STOP_REASONS[report.stopped]) \
        if report.stopped in STOP_REASONS else NOT_STOPPED
    share = f"{100 * last.runs / report.grid_runs:.0f} %" if report.grid_runs else "–"
    section.add(Paragraph(
        f"{len(report.rounds)} rounds, {last.runs} runs: {share} of the full grid's "
        f"{report.grid_runs}; " + stop.format(n=_stable(report), budget=report.budget) + ".", "lead"))
    section.add(table(_rounds_frame(report), "Per round: the runs it added, the runs made so "
                      "far, the configuration the selection chose from them and the levels "
                      "its comparisons could not tell from the best."))
    return section


def _stable(report: ReportInput) -> int:
    """The stop rule's rounds: the runs of the last rounds that agree."""
    answers = [r.answer() for r in report.rounds]
    count = 0
    for answer in reversed(answers[:-1]):
        if answer != answers[-1]:
            break
        count += 1
    return count


def cost_line(report: ReportInput, best: Best) -> list[str]:
    """How many runs the answer cost against the full grid (a sequential design only)."""
    if not report.rounds or not best.configuration or not report.grid_runs:
        return []
    runs = report.rounds[-1].runs
    return [f"This answer cost {runs} runs, {100 * runs / report.grid_runs:.0f} % of the full "
            f"grid's {report.grid_runs} (sequential design, {len(report.rounds)} rounds)."]


def precision_notes(report: ReportInput, best: Best) -> list[str]:
    """One note per factor whose tie set may come from the design's size: two or more levels
    tied with the best while its comparisons are at least WIDE times as wide as the full
    grid's would be; it says when the cost, not the data, then made the choice."""
    notes = []
    for name, choice in (best.factors or {}).items():
        width = report.widths.get(name)
        if width is None or width < WIDE or len(choice.tied_with_best) < 2:
            continue
        tied = ", ".join(choice.tied_with_best)
        note = (f"{name}: {tied} are tied with the best, but with these runs the comparisons "
                f"of {name}'s levels are {width:.2f} times as wide as the full grid's would be "
                f"(same error variance), so the tie may come from the design's size rather "
                f"than from equal levels.")
        if choice.chosen != choice.best_level:
            note += (f" {choice.chosen} was chosen as the cheapest of them because the data "
                     f"could not separate them, not because it is as good; more runs "
                     f"(`doe augment`, or a sequential design) would decide.")
        notes.append(note)
    return notes
