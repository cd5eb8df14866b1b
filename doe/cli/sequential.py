"""`doe run` on a sequential design: run a round, choose, add the next round, until settled.

The rounds themselves (what a round adds, when the sequence stops, the record) belong to
`doe.design.sequential`; this module wires them to the runner (which makes a round's runs)
and to the selection of the report (which reads them), the two layers a design cannot see.
"""

from __future__ import annotations

import dataclasses
from typing import Callable

import pandas as pd

from doe.design.sequential import (STOP_REASONS, Round, budget, next_cells, read_rounds,
                                   runs_of, stop_reason, write_rounds)

from ..core.grid import design_cells

def round_answer(study, table: pd.DataFrame) -> tuple[dict, dict, list[str]]:
    """(chosen levels, factor -> levels tied with the best, notes) from the finished runs of
    `table`, by the study's selection with the stop rule's alpha and responses."""
    from analysis.report import from_study
    from analysis.report.best import choose
    from analysis.report.status import finished_rows

    report = from_study(study, table)
    report = dataclasses.replace(report, selection=stop_selection(study))
    best, notes = choose(report, finished_rows(table))
    if not best.configuration:
        return {}, {}, notes + [best.error or "no configuration could be chosen"]
    ties = {f: sorted(d.tied_with_best) for f, d in best.factors.items()}
    return dict(best.configuration), ties, notes


def stop_selection(study):
    """The selection the stop rule decides with: its alpha and responses where it sets them."""
    selection, stop = study.spec.selection, study.spec.design.stop
    update = {}
    if stop.alpha is not None:
        update["alpha"] = stop.alpha
    if stop.responses:
        update["goals"] = {r: g for r, g in selection.goals.items() if r in stop.responses}
    return selection.model_copy(update=update)


def run_rounds(study, run_round: Callable[[object], pd.DataFrame],
               echo: Callable[[str], None] = lambda line: None) -> tuple[list[Round], str]:
    """Run the sequence from where its record stops; returns (rounds, why it stopped).

    `run_round(study)` makes every run of the design so far that has no result and returns
    the results table of those runs. Each round's cells are recorded before they run and its
    answer once analysed, so a killed sequence resumes at its round and runs no cell twice."""
    rounds = read_rounds(study)
    if not rounds:
        start = design_cells(study)
        rounds = [Round(0, start, runs_of(study, start))]
        write_rounds(study, rounds)
    while True:
        last = rounds[-1]
        table = run_round(study)
        if not last.analysed:
            choice, ties, notes = round_answer(study, table)
            last = dataclasses.replace(last, choice=choice, ties=ties, notes=notes)
            rounds[-1] = last
            write_rounds(study, rounds)
            echo(round_line(study, last))
        limit = budget(study)
        reason = stop_reason(rounds, study.spec.design, study.spec.replicates, limit)
        added = [] if reason else next_cells(study, last, limit - last.runs)
        if not reason and not added:
            # nothing fits: the budget's remainder is smaller than a cell in every block
            reason = "budget" if limit - last.runs < study.spec.design.step else "exhausted"
        if reason:
            write_rounds(study, rounds, stopped=reason)
            return rounds, reason
        rounds.append(Round(len(rounds), added, last.runs + runs_of(study, added)))
        write_rounds(study, rounds)


def round_line(study, round_: Round) -> str:
    """'round 2: +10 runs, 80 in all: EN=ACE, PYR=1 (ties EN: ACE/HIST)'."""
    added = f"{round_.runs} runs" if round_.index == 0 else \
        f"+{runs_of(study, round_.added)} runs, {round_.runs} in all"
    return f"round {round_.index}: {added}: {answer_text(round_)}"


def answer_text(round_: Round) -> str:
    """'EN=ACE, PYR=1 (ties EN: ACE/HIST; CH: G/RGB)', or 'no choice yet'."""
    if not round_.choice:
        return "no choice yet" + (f" ({round_.notes[-1]})" if round_.notes else "")
    chosen = ", ".join(f"{f}={v}" for f, v in round_.choice.items())
    tied = "; ".join(f"{f}: {'/'.join(t)}" for f, t in (round_.ties or {}).items() if len(t) > 1)
    return chosen + (f" (ties {tied})" if tied else " (no ties)")


def stop_text(study, reason: str) -> str:
    return STOP_REASONS[reason].format(n=study.spec.design.stop.stable_rounds, budget=budget(study))
