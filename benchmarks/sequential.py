"""Benchmark: sequential designs replayed on a finished full-grid study, the full grid's own
answer as the oracle.

    python benchmarks/sequential.py [--study studies/baiae.yaml] [--start 45 60 75]
                                    [--step 5 10 15] [--budget N] [--stable 2]
                                    [--model linear] [--focus tied|all] [--generated]
                                    [--rounds]

For each start size and step it builds the study's design as `design: {type: sequential,
start: {type: optimal, runs: START}, step: STEP, ...}` and runs the sequence with the same
code as `doe run` (doe.cli.sequential.run_rounds), except that a round's runs are not made but
looked up in the finished study's results by run id (a cell's id does not depend on the design
that chose it). The study must have been run in full (`doe run`), or `--generated` replays the
results tests/report/study_results.py makes for its grid. The rounds' record goes to a
temporary folder, never to the study's output.

Prints, per start and step: the runs used, the round at which the answer first equalled the
full grid's (or lay inside every factor's full-grid tie set) and its runs, why it stopped,
and the final answer against the full grid's. `--rounds` adds every round.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from doe.cli.sequential import round_answer, run_rounds  # noqa: E402
from doe.core.errors import DoeError  # noqa: E402
from doe.core.grid import design_cells, expand  # noqa: E402
from doe.core.schema import DesignSpec  # noqa: E402
from doe.core.study import load_study  # noqa: E402
from doe.design.sequential import Round  # noqa: E402
from runners.store import study_table  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def sequential_study(study, output: Path, start: int, step: int, budget, stable: int, model,
                     focus: str):
    design = DesignSpec(type="sequential", step=step, budget=budget, model=model, focus=focus,
                        start=DesignSpec(type="optimal", runs=start, model=model),
                        stop={"stable_rounds": stable})
    spec = study.spec.model_copy(update={"design": design, "augment": []})
    return dataclasses.replace(study, spec=spec, output=output)


def replay(study, table) -> tuple[list[Round], str]:
    """The rounds of the sequential `study`, each round's runs looked up in `table`."""
    by_id = table.set_index("run_id")

    def look_up(current):
        ids = [run.run_id for run in expand(current)]
        missing = [i for i in ids if i not in by_id.index]
        if missing:
            raise DoeError(f"{len(missing)} runs of the design have no result in the full grid")
        return by_id.loc[ids].reset_index()
    return run_rounds(study, look_up)


def answer_of(round_: Round) -> tuple:
    return round_.choice or {}, {f: tuple(t) for f, t in (round_.ties or {}).items()}


def agrees(answer: tuple, oracle: tuple) -> str:
    """'= full grid', 'inside ties' (every chosen level among the full grid's levels tied
    with its best), or 'differs'."""
    choice, ties = answer
    if not choice:
        return "differs"
    if answer == oracle:
        return "= full grid"
    inside = all(level in oracle[1].get(f, (oracle[0].get(f),)) for f, level in choice.items())
    return "inside ties" if inside else "differs"


def text(answer: tuple) -> str:
    choice, ties = answer
    chosen = ", ".join(f"{f}={lv}" for f, lv in choice.items()) or "none"
    tied = "; ".join(f"{f}: {'/'.join(t)}" for f, t in ties.items() if len(t) > 1)
    return f"{chosen} ({tied or 'no ties'})"


def _model(value: str):
    return int(value) if value.isdigit() else value


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--study", type=Path, default=ROOT / "studies" / "baiae.yaml")
    parser.add_argument("--start", type=int, nargs="+", default=[45, 60, 75])
    parser.add_argument("--step", type=int, nargs="+", default=[5, 10, 15])
    parser.add_argument("--budget", type=int, default=None)
    parser.add_argument("--stable", type=int, default=2)
    parser.add_argument("--model", default="linear", help="the design's model")
    parser.add_argument("--focus", choices=["tied", "all"], default="tied")
    parser.add_argument("--generated", action="store_true",
                        help="replay generated results instead of the study's own")
    parser.add_argument("--rounds", action="store_true", help="print every round")
    args = parser.parse_args()
    study = load_study(args.study, check_images=False)
    if args.generated:
        from tests.report.study_results import results_for

        table = results_for(study)
    else:
        table = study_table(study, expand(study))
        pending = int((table["status"] == "pending").sum())
        if pending:
            print(f"{args.study}: {pending} runs have no result: run the study in full first "
                  "(doe run), or pass --generated")
            return 1
    grid = len(design_cells(study))
    choice, ties, _ = round_answer(study, table)
    oracle = (choice, {f: tuple(t) for f, t in ties.items()})
    source = "generated" if args.generated else "its own"
    print(f"{study.name}: {grid} runs in the full grid ({source} results); the full grid "
          f"chooses {text(oracle)}")
    print(f"{'start':>5} {'step':>4}  {'first agrees':>16}  {'stopped':>16}  final answer")
    for start in args.start:
        for step in args.step:
            with tempfile.TemporaryDirectory() as output:
                started = time.perf_counter()
                sequence = sequential_study(study, Path(output), start, step, args.budget,
                                            args.stable, _model(args.model), args.focus)
                try:
                    rounds, reason = replay(sequence, table)
                except DoeError as error:
                    print(f"{start:5d} {step:4d}  error: {error}")
                    continue
                seconds = time.perf_counter() - started
            print(_row(start, step, rounds, reason, oracle, grid, seconds))
            if args.rounds:
                for r in rounds:
                    print(f"      round {r.index:2d}: {r.runs:4d} runs  "
                          f"{text(answer_of(r))}  [{agrees(answer_of(r), oracle)}]")
    print(f"(load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    return 0


def _row(start, step, rounds, reason, oracle, grid, seconds) -> str:
    first = next((r for r in rounds if agrees(answer_of(r), oracle) != "differs"), None)
    reached = f"round {first.index}, {first.runs:3d}" if first else "never"
    last = rounds[-1]
    stopped = f"{reason} {last.runs:3d} ({100 * last.runs / grid:.0f} %)"
    final = answer_of(last)
    return (f"{start:5d} {step:4d}  {reached:>16}  {stopped:>16}  {text(final)} "
            f"[{agrees(final, oracle)}; {seconds:.1f} s]")


if __name__ == "__main__":
    sys.exit(main())
