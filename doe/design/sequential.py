"""A sequential design: a starting design, then rounds of cells added where the choice is open.

`design: {type: sequential, start: {type: optimal, runs: 60}, step: 10, budget: 180, stop:
{stable_rounds: 2}}`. Round 0 is the starting design (full, fractional or optimal). After a
round's runs are made the study's selection picks the best configuration and, per factor, the
levels tied with the best; the next round adds `step` runs chosen from the cells that (a) the
selection's analysis reads (its `where` / `exclude`: a run it never reads cannot change the
choice) and (b) have every factor at a level still tied with the best (focus `tied`, the
default; when fewer of those are left than the step, the rest comes from any cell in (a)).
Among those the new cells are D-optimal for `model` given the runs made. It stops when the
choice and every tie set have been the same after `stable_rounds` + 1 consecutive rounds, when
not one more cell fits in `budget` runs, or when no cell is left.

Why "tied" and D-optimal, not an L-optimal choice of the contrasts between tied levels (the
I-criterion with those contrasts as its region): both were replayed on the reference study's
finished full grid (benchmarks/sequential.py, while this was built); the contrast criterion
puts every new run on the few cells that compare the current best with its rivals, so the
other factors' estimates barely improve, the tie sets stall, and the rule stopped early on a
wrong answer. Restricting the candidates to the undecided levels and spreading the runs
D-optimally over them improves every comparison still open.

The rounds are recorded in OUTPUT/sequential.json (this module reads and writes it): the cells
each round added, and, once analysed, the choice and tie sets after it. `doe run` resumes from
it: a round whose cells are recorded is never chosen again, so a killed study runs no cell
twice (a cell's run ids do not depend on the round that chose it).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field

from doe.core import registry
from doe.core.atomic import write_bytes_atomic
from doe.core.errors import DoeError, StudyError
from doe.core.levels import as_level_list

from .cells import (StudyDesign, augment_cells, choose_cells, comparison_widths,
                    describe_design, run_counts)
from .errors import DesignError

ROUNDS_FILE = "sequential.json"
# why a sequence stopped, in words ({n}: stable rounds, {budget}: runs), for doe run and report
STOP_REASONS = {"settled": "the choice and every tie set stayed the same for {n} rounds",
                "budget": "not one more cell fits in the budget of {budget} runs",
                "exhausted": "no cell the selection reads was left to add"}

Cell = dict[str, str]


@dataclass(frozen=True)
class Round:
    """One round: the cells it added (round 0: the starting design), the runs in the design
    after it, and, once its runs are analysed, the chosen configuration and each factor's
    levels tied with the best (None before)."""

    index: int
    added: list[Cell]
    runs: int
    choice: dict[str, str] | None = None
    ties: dict[str, list[str]] | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def analysed(self) -> bool:
        return self.choice is not None

    def answer(self) -> tuple:
        """What the stop rule compares: the choice and every tie set (order-free)."""
        return (tuple(sorted((self.choice or {}).items())),
                tuple(sorted((f, tuple(sorted(t))) for f, t in (self.ties or {}).items())))


def rounds_path(study):
    return study.output / ROUNDS_FILE


def read_record(study) -> tuple[list[Round], str | None]:
    """The recorded rounds (none before the first `doe run`) and why the sequence stopped
    (None while it goes on)."""
    path = rounds_path(study)
    if not path.exists():
        return [], None
    try:
        raw = json.loads(path.read_text())
        return [Round(**entry) for entry in raw["rounds"]], raw.get("stopped")
    except (ValueError, KeyError, TypeError) as error:
        raise DoeError(f"{path}: not a sequential design's record ({error}); delete it to "
                       "start the sequence again") from None


def read_rounds(study) -> list[Round]:
    return read_record(study)[0]


def write_rounds(study, rounds: list[Round], stopped: str | None = None) -> None:
    """Record the rounds (and why the sequence stopped), atomically: a killed `doe run` leaves
    the old record or the new."""
    blob = json.dumps({"rounds": [dataclasses.asdict(r) for r in rounds], "stopped": stopped},
                      indent=1)
    write_bytes_atomic(rounds_path(study), blob.encode())


def selection_scope(study) -> tuple[dict, dict]:
    """(where, exclude) of the analysis the selection uses, on factors only: the cells whose
    runs it reads. ({}, {}) when it names none."""
    name = study.spec.selection.analysis
    spec = next((a for a in study.spec.analyses if a.name == name), None)
    if spec is None:
        return {}, {}

    def on_factors(rule):
        return {f: {str(v) for v in as_level_list(levels)}
                for f, levels in (rule or {}).items() if f in study.factors}
    return on_factors(spec.where), on_factors(spec.exclude)


def in_scope(study, cell: Cell) -> bool:
    """True for a cell whose runs the selection's analysis reads."""
    where, exclude = selection_scope(study)
    return all(cell[f] in levels for f, levels in where.items()) and \
        not any(cell[f] in levels for f, levels in exclude.items())


def scoped_study(study):
    """The study with every factor cut to the levels the selection's analysis reads, and its
    design the sequence's starting design: a fixed design chosen from these cells only (with a
    SET factor, its blocks are then the sets the selection reads)."""
    where, exclude = selection_scope(study)
    factors = {}
    for name, factor in study.factors.items():
        keep = [lv for lv in factor.levels if (name not in where or lv.name in where[name])
                and lv.name not in exclude.get(name, ())]
        factors[name] = dataclasses.replace(factor, levels=tuple(keep))
    spec = study.spec.model_copy(update={"design": study.spec.design.start, "augment": []})
    return dataclasses.replace(study, factors=factors, spec=spec)


def recorded_cells(study, candidates: list[Cell]) -> list[Cell]:
    """Every cell the recorded rounds added after the start, in round order; a cell that is
    no longer a candidate (the study changed since) is an error naming the record."""
    allowed = {tuple(c.items()) for c in candidates}
    cells = []
    for round_ in read_rounds(study)[1:]:
        for raw in round_.added:
            cell = {name: str(raw.get(name)) for name in study.factors}
            if tuple(cell.items()) not in allowed:
                raise DoeError(f"{rounds_path(study)}: round {round_.index} holds the cell "
                                  f"{_cell_text(cell)}, which the study no longer allows; "
                                  "delete the file to start the sequence again")
            cells.append(cell)
    return cells


def _cell_text(cell: Cell) -> str:
    return ", ".join(f"{f}={v}" for f, v in cell.items())


def undecided(round_: Round):
    """A test of a cell: every factor the selection chose is at a level still tied with its
    best after `round_`."""
    ties = {f: set(levels) for f, levels in (round_.ties or {}).items()}
    return lambda cell: all(cell[f] in levels for f, levels in ties.items() if f in cell)


def stop_reason(rounds: list[Round], design, runs_per_cell: int, budget: int) -> str | None:
    """Why the sequence stops after its last (analysed) round: "settled" when the choice and
    tie sets are the same over the last `stable_rounds` + 1 rounds, "budget" when not one more
    cell fits in `budget` runs; None to go on. `runs_per_cell`: the runs of one cell."""
    stable = design.stop.stable_rounds
    if rounds[-1].choice and len(rounds) > stable and \
            len({r.answer() for r in rounds[-stable - 1:]}) == 1:
        return "settled"
    if rounds[-1].runs + runs_per_cell > budget:
        return "budget"
    return None


def runs_of(study, cells: list[Cell]) -> int:
    """The runs of `cells` (their replicates)."""
    return int(run_counts(study, cells).sum()) if cells else 0


def start_cells(study, candidates: list[Cell]) -> list[Cell]:
    """Round 0: the starting design, chosen from the candidates the selection's analysis
    reads (errors name `design.start`)."""
    scoped = scoped_study(study)
    allowed = [cell for cell in candidates if in_scope(study, cell)]
    if not allowed:
        raise study.error(("design",), "the selection's analysis reads no cell of the grid, "
                          "so a sequential design has nothing to choose from")
    if scoped.spec.design.type == "full":
        return allowed
    try:
        return choose_cells(scoped, allowed)
    except StudyError as error:
        rest = tuple(error.path.split(".")[1:]) if error.path else ()
        raise study.error(("design", "start") + rest, error.message) from None


def sequential_cells(study, candidates: list[Cell]) -> list[Cell]:
    """The cells of a sequential design so far: its start, then every recorded round's."""
    design = study.spec.design
    start = start_cells(study, candidates)
    runs = runs_of(study, start)
    if design.budget is not None and design.budget < runs:
        raise study.error(("design", "budget"), f"a budget of {design.budget} runs is below "
                          f"the starting design's {runs}")
    seen = {tuple(cell.items()) for cell in start}
    added = [cell for cell in recorded_cells(study, candidates)
             if tuple(cell.items()) not in seen]
    return start + added


def budget(study) -> int:
    """The sequence's run budget: `budget`, else every run the selection's analysis reads."""
    from doe.core.grid import iter_cells

    if study.spec.design.budget is not None:
        return study.spec.design.budget
    cells = [cell for cell in iter_cells(study) if in_scope(study, cell)]
    return runs_of(study, cells)


def next_cells(study, last: Round, room: int) -> list[Cell]:
    """The cells the next round adds after `last`: `step` runs (at most `room`, what is left
    of the budget) D-optimal for the design's
    model given the cells so far, from the cells in the selection's scope. With focus `tied`
    they are drawn from the cells whose levels are all still tied with the best, as many as
    are left, and the rest of the step from any cell in scope. Empty when none is left."""
    design = study.spec.design
    scoped = dataclasses.replace(scoped_study(study), spec=study.spec)
    wanted = max(1, min(design.step, room) // max(1, study.spec.replicates))
    added = _undecided_cells(scoped, wanted, last) if design.focus == "tied" else []
    if len(added) < wanted:
        spec = study.spec.model_copy(update={"augment": list(study.spec.augment) + added})
        try:
            added += augment_cells(dataclasses.replace(scoped, spec=spec), wanted - len(added),
                                   model=design.model)
        except DesignError:  # nothing (or too little) left to add
            pass
    return added


def _undecided_cells(scoped, wanted: int, last: Round) -> list[Cell]:
    """Up to `wanted` cells at levels all still tied with the best (whole blocks: a SET
    factor's levels all get each cell), fewer when fewer are left."""
    block = scoped.factor_for_role("SET")
    size = len(block.levels) if block is not None and len(block.levels) > 1 else 1
    for runs in range(wanted, size - 1, -size):
        try:
            return augment_cells(scoped, runs, model=scoped.spec.design.model,
                                 among=undecided(last))
        except DesignError:
            continue
    return []


def describe_study_design(study, model=None) -> StudyDesign:
    """`describe_design`, for a sequential design measured against the cells its selection
    reads (the only ones it may run), with its start, step, budget and rounds in the notes."""
    if study.spec.design.type != "sequential":
        return describe_design(study, model)
    scoped = dataclasses.replace(scoped_study(study), spec=study.spec)
    result = describe_design(scoped, model)
    return dataclasses.replace(result, notes=sequence_notes(study, result) + result.notes)


def study_widths(study, result: StudyDesign) -> dict[str, float]:
    """`comparison_widths` of the study's design; a sequential design's against the cells its
    selection reads."""
    if study.spec.design.type == "sequential":
        study = dataclasses.replace(scoped_study(study), spec=study.spec)
    return comparison_widths(study, result)


def sequence_notes(study, result: StudyDesign) -> list[str]:
    design, start = study.spec.design, study.spec.design.start
    where, exclude = selection_scope(study)
    scope = "every cell of the grid" if not (where or exclude) else \
        f"the {len(result.candidates)} cells the selection's analysis " \
        f"{study.spec.selection.analysis!r} reads"
    size = f"{start.runs} runs" if start.type == "optimal" else "its cells"
    rounds = read_rounds(study)
    done = (f"{len(rounds)} rounds recorded so far, {rounds[-1].runs} runs."
            if rounds else "No round has run yet.")
    focus = ("from the cells whose levels are all still tied with the best"
             if design.focus == "tied" else "from any cell")
    article = "an" if start.type[0] in "aeiou" else "a"
    short = ([f"A step of {design.step} runs adds {100 * design.step / start.runs:.0f} % "
              f"to the start: {design.stop.stable_rounds} unchanged rounds then test little "
              f"(replayed on the reference study, steps under a tenth of the start settled "
              f"early on a wrong answer); a step of a tenth or more is safer."]
             if start.type == "optimal" and design.step < 0.1 * start.runs else [])
    return [f"Sequential: round 0 is {article} {start.type} design ({size}) from {scope}; each "
            f"later round adds {design.step} runs {focus}, D-optimal for {design.model!r}; "
            f"budget {budget(study)} runs; it stops when the choice and every tie set are "
            f"unchanged for {design.stop.stable_rounds} rounds. {done}"] + short


def study_cells(study, candidates: list[Cell]) -> list[Cell]:
    """The registered chooser: a sequential design's cells, or a fixed design's."""
    if study.spec.design.type == "sequential":
        return sequential_cells(study, candidates)
    return choose_cells(study, candidates)


registry.provide_cell_chooser(study_cells)
