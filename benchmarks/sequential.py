"""Benchmark: a sequential design replayed on a finished full-grid study, the full grid's own
answer as the oracle.

    python benchmarks/sequential.py [--study studies/baiae.yaml] [--start 70] [--step 28]
                                    [--budget N] [--stable 2] [--start-model linear]
                                    [--model linear] [--focus all|tied] [--generated]

Round 0 runs a D-optimal start of `--start` runs for `--start-model` (`design: {type:
optimal}`), each later round adds `--step` runs D-optimal for `--model` given those already made
(`doe augment`'s choice, in whole blocks of the SET factor; `--focus tied`: only among the cells
whose levels are all still tied with the best); after each round the study's selection picks the best configuration from
the runs made so far. It stops when the configuration and every factor's tie set have not
changed for `--stable` rounds, or at the budget (default: the grid). Every run is looked up in
the finished study's results by its run id (a cell's id does not depend on the design that
chose it), so nothing is run: the study must have been run in full (`doe run`), or
`--generated` replays the results tests/report/study_results.py makes for its grid.

Prints per round the runs, the choice and the tie sets, whether they equal the full grid's,
and the runs the answer cost against the grid. This is the measurement behind a sequential
design (issue 29); the design type itself is not built yet.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analysis.report import from_study  # noqa: E402
from analysis.report.best import choose  # noqa: E402
from analysis.report.status import finished_rows  # noqa: E402
from doe.core.grid import design_cells, expand  # noqa: E402
from doe.core.errors import DoeError  # noqa: E402
from doe.core.schema import DesignSpec  # noqa: E402
from doe.core.study import load_study  # noqa: E402
from doe.design.cells import augment_cells  # noqa: E402
from runners.store import study_table  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@dataclasses.dataclass(frozen=True)
class Round:
    runs: int
    configuration: tuple
    ties: tuple  # (factor, tied levels) in factor order

    def answer(self) -> tuple:
        return self.configuration, self.ties


def _answer(report, table) -> tuple[tuple, tuple]:
    best, _ = choose(report, finished_rows(table))
    if not best.configuration:
        return (), ()
    return (tuple(best.configuration.items()),
            tuple((f, tuple(sorted(d.tied_with_best))) for f, d in best.factors.items()))


def _with_design(study, design: DesignSpec, augment: list[dict]):
    spec = study.spec.model_copy(update={"design": design, "augment": augment})
    return dataclasses.replace(study, spec=spec)


def _undecided(round_: Round):
    """A test of a cell: every chosen factor at a level still tied with the best."""
    allowed = {f: set(tied) for f, tied in round_.ties}
    return lambda cell: all(str(cell[f]) in levels for f, levels in allowed.items() if f in cell)


def _augment(current, step: int, model, round_: Round, focus: str) -> list[dict]:
    """The round's new cells: D-optimal among all candidates, or (focus "tied") among those
    whose levels are still tied with the best — all candidates when too few of those are left."""
    if focus == "tied":
        try:
            return augment_cells(current, step, model=model, among=_undecided(round_))
        except ValueError:  # a DesignError: too few undecided cells left
            pass
    return augment_cells(current, step, model=model)


def replay(study, table, *, start: int, step: int, budget: int, stable: int, start_model,
           model, focus: str = "all"):
    """The rounds of a sequential design over `study` whose results are `table` (the full
    grid's); returns the list of Round."""
    by_id = table.set_index("run_id")
    design = DesignSpec(type="optimal", runs=start, model=start_model)
    current = _with_design(study, design, [])
    rounds: list[Round] = []
    while True:
        ids = [run.run_id for run in expand(current)]
        rows = by_id.loc[[i for i in ids if i in by_id.index]].reset_index()
        configuration, ties = _answer(from_study(current, rows), rows)
        rounds.append(Round(len(ids), configuration, ties))
        settled = len(rounds) > stable and len({r.answer() for r in rounds[-stable - 1:]}) == 1
        if settled or len(ids) + step > budget:
            return rounds
        added = _augment(current, step, model, rounds[-1], focus)
        current = _with_design(current, design, list(current.spec.augment) + added)


def _inside_ties(answer: tuple, oracle: tuple) -> bool:
    """Every chosen level is among the full grid's levels tied with its best."""
    ties = dict(oracle[1])
    return all(level in ties.get(f, (level,)) for f, level in answer[0])


def _text(answer: tuple) -> str:
    configuration, ties = answer
    chosen = ", ".join(f"{f}={lv}" for f, lv in configuration) or "none"
    tied = "; ".join(f"{f}: {'/'.join(t)}" for f, t in ties if len(t) > 1) or "no ties"
    return f"{chosen} ({tied})"


def _model(text: str):
    return int(text) if text.isdigit() else text


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", type=Path, default=ROOT / "studies" / "baiae.yaml")
    parser.add_argument("--start", type=int, default=70)
    parser.add_argument("--step", type=int, default=28)
    parser.add_argument("--budget", type=int, default=None)
    parser.add_argument("--stable", type=int, default=2)
    parser.add_argument("--start-model", default="linear", help="the start design's model")
    parser.add_argument("--model", default="linear", help="the augmentation rounds' model")
    parser.add_argument("--focus", choices=["all", "tied"], default="all",
                        help="rounds draw from every cell, or from the levels still tied")
    parser.add_argument("--generated", action="store_true",
                        help="replay generated results instead of the study's own")
    args = parser.parse_args()
    study = load_study(args.study, check_images=False)
    if args.generated:
        from tests.report.study_results import results_for

        table = results_for(study)
    else:
        table = study_table(study, expand(study))
        if (table["status"] == "pending").any():
            print(f"{args.study}: {int((table['status'] == 'pending').sum())} runs have no "
                  "result: run the study in full first (doe run), or pass --generated")
            return 1
    grid = len(design_cells(study))
    started = time.perf_counter()
    oracle = _answer(from_study(study, table), table)
    try:
        rounds = replay(study, table, start=args.start, step=args.step,
                        budget=args.budget or grid, stable=args.stable,
                        start_model=_model(args.start_model), model=_model(args.model),
                        focus=args.focus)
    except (DoeError, ValueError) as error:  # a DesignError is a ValueError
        print(f"error: {error}")
        return 2
    print(f"{study.name}: {grid} runs in the grid ({'generated' if args.generated else 'its own'} "
          f"results); full grid chooses {_text(oracle)}")
    for i, r in enumerate(rounds):
        same = "= full grid" if r.answer() == oracle else (
            "inside the full grid's ties" if _inside_ties(r.answer(), oracle) else "differs")
        print(f"  round {i}: {r.runs:4d} runs  {_text(r.answer())}  [{same}]")
    last = rounds[-1]
    why = "settled" if len(rounds) > args.stable and len(
        {r.answer() for r in rounds[-args.stable - 1:]}) == 1 else "budget spent"
    print(f"stopped ({why}) at {last.runs} runs, {100 * last.runs / grid:.0f} % of the grid; "
          f"{time.perf_counter() - started:.1f} s (load {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
