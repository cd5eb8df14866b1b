"""The best-configuration section and best.json: desirability ranking, tied levels, cost."""

from __future__ import annotations

from dataclasses import replace

import pandas as pd

from analysis.errors import AnalysisError
from analysis.selection import SelectionRequest, best_configuration
from doe.core.best import Best
from doe.core.levels import BLOCK_ROLES
from doe.core.responses import ACCURACY_RESPONSES, better
from doe.core.schema import GoalSpec

from .document import Paragraph, Section
from .formatting import table
from .inputs import ReportInput


def _declared_goals(report: ReportInput, done: pd.DataFrame) -> dict:
    """The study's goals; when it declares none, the defaults plus pose accuracy (smaller is
    better) wherever the runs measured it against ground truth."""
    goals = dict(report.selection.goals)
    if "goals" in report.selection.model_fields_set:
        return goals
    for response in ACCURACY_RESPONSES:
        if response in done and pd.to_numeric(done[response], errors="coerce").notna().any():
            goals[response] = GoalSpec(goal=better(response))
    return goals


def _usable_goals(report: ReportInput, done: pd.DataFrame, notes: list[str]) -> dict:
    """Goals whose response has at least one value; the others are named in a note."""
    goals = {}
    for response, goal in _declared_goals(report, done).items():
        values = pd.to_numeric(done[response], errors="coerce") if response in done else None
        if values is None or not values.notna().any():
            notes.append(f"The goal on {response} is left out: no run has a value for it yet.")
        else:
            goals[response] = goal
    return goals


def _subset(report: ReportInput):
    """Factors, rows and model of the analysis the selection names (else: all factors)."""
    name = report.selection.analysis
    spec = next((a for a in report.declared_analyses() if a.name == name), None)
    if spec is None:
        return list(report.factors), None, None, "interaction", "drop", []
    random = list(spec.random or [])
    fixed = [f for f in (spec.factors or report.factors) if f not in random]
    return fixed + random, spec.where, spec.exclude, spec.model, spec.failed, random


def choose(report: ReportInput, done: pd.DataFrame) -> tuple[Best, list[str]]:
    """best_configuration on the finished runs; on failure a Best with `error`, and a note."""
    notes: list[str] = _legacy_cost_notes(done, report.selection.cost)
    goals = _usable_goals(report, done, notes)
    factors, where, exclude, model, failed, random = _subset(report)
    selection = report.selection
    # the image set is a block, not a choice: it stays in the tie model but is never "chosen",
    # and so is the water of a stereo tank (doe.core.levels.BLOCK_ROLES); random blocks of
    # the selection's analysis are blocks too, and make the tie model mixed
    blocks = [f for f in factors if report.roles.get(f) in BLOCK_ROLES or f in random]
    choices = [f for f in factors if f not in blocks]

    def attempt(tie_model, subset=None):
        return best_configuration(done, SelectionRequest(
            factors=choices, blocks=[b for b in blocks if subset is None or b != selection.per],
            goals=goals, cost=selection.cost, alpha=selection.alpha, model=tie_model,
            where=subset or where, exclude=exclude,
            failed=failed, random_blocks=bool(random)))
    best, notes = _attempted(attempt, model, notes)
    if selection.per and best.configuration is not None:
        best = replace(best, per=_per_level(report, attempt, model, where, exclude),
                       per_factor=selection.per)
    return best, notes


def _per_level(report: ReportInput, attempt, model, where, exclude) -> dict:
    """`selection: {per: F}`: each level of F chosen on its own runs (F then a constant); the
    levels the selection's analysis keeps only."""
    factor, per = report.selection.per, {}
    kept = [str(v) for v in (where or {}).get(factor, report.factors.get(factor, []))]
    dropped = {str(v) for v in (exclude or {}).get(factor, [])}
    for level in [lv for lv in report.factors.get(factor, []) if lv in kept and
                  lv not in dropped]:
        subset = {**(where or {}), factor: [level]}
        best, _ = _attempted(lambda tie: attempt(tie, subset), model, [])
        per[level] = ({"configuration": None, "error": best.error} if best.error else
                      {"configuration": best.configuration, "best_cell": best.best_cell,
                       "n_runs": best.n_runs})
    return per


def _attempted(attempt, model, notes: list[str]):
    """attempt(model) → (Best, notes): on the interaction model, else main effects when
    empty cells leave a level's mean unestimable; a Best with `error` when neither fits."""
    try:
        try:
            return attempt(model), notes
        except ValueError as error:
            # empty cells (a partial or constrained grid) can leave the interaction model
            # unable to estimate a level's mean; main effects still rank the levels
            if model == "linear" or isinstance(error, AnalysisError):
                raise
            notes.append("The tie model cannot estimate every level's mean from these runs "
                         "(empty cells); the levels are compared on main effects instead.")
            return attempt("linear"), notes
    except ValueError as error:  # AnalysisError is a ValueError too
        notes.append(f"No best configuration can be chosen yet: {error}.")
        return Best.failed(str(error)), notes


def per_level_table(result: Best):
    """One row per level of the `per:` factor: its own choice and its best cell's responses."""
    rows = []
    for level, choice in result.per.items():
        configuration = choice.get("configuration")
        cell = {k: v for k, v in choice.get("best_cell", {}).items()
                if k not in (configuration or {}) and k != result.per_factor}
        rows.append({result.per_factor: level,
                     "chosen": ", ".join(f"{f} = {lv}" for f, lv in configuration.items())
                     if configuration else f"none ({choice.get('error')})",
                     "runs": choice.get("n_runs", 0),
                     "best cell": ", ".join(f"{k} {_cell_value(v)}" for k, v in cell.items())})
    return table(pd.DataFrame(rows), f"Per {result.per_factor}: the configuration chosen on "
                                     f"that level's runs alone, and its best cell.")


def _cell_value(value) -> str:
    return f"{value:.3g}" if isinstance(value, float) else str(value)


def _tied_costs(choice, cost: str | None) -> dict[str, str]:
    """{'cost of tied levels (cpu_time_s)': 'OR 3.1 ± 0.2, ACE 5.0 ± 0.4'}; {} without a cost."""
    if not cost or not choice.cost:
        return {}
    spread = choice.cost_sd or {}
    parts = [f"{lv} {_number(mean)} ± {_number(spread.get(lv))}"
             for lv, mean in choice.cost.items()]
    return {f"cost of tied levels ({cost})": ", ".join(parts)}


def _number(value) -> str:
    return "–" if value is None or value != value else f"{value:.3g}"


def _legacy_cost_notes(done: pd.DataFrame, cost: str | None) -> list[str]:
    """A note when some costs were measured before shared work was charged to every run."""
    if not cost or "cost_basis" not in done:
        return []
    legacy = int((done["cost_basis"] == "legacy").sum())
    if not legacy:
        return []
    return [f"{legacy} of {len(done)} runs were measured before shared enhancement was charged "
            f"to every run that used it (cost_basis = legacy): their {cost} counts an enhanced "
            f"image only in the run that made it, so the cheapest level among tied ones may "
            f"reflect the order the runs ran in. Re-run those runs (delete their results) for "
            f"comparable costs."]


def best_section(result: Best, notes: list[str], tables: dict, surface=()) -> Section:
    """The section; `surface`: paragraphs on the continuous factors' fitted optimum, shown
    right after the recommendation."""
    section = Section("Best configuration", anchor="best")
    section.add(*[Paragraph(n, "note") for n in notes])
    if not result.configuration:
        return section
    chosen = ", ".join(f"{f} = {lv}" for f, lv in result.configuration.items())
    section.add(Paragraph(f"Recommended: {chosen}.", "lead"), *surface)
    if result.model_kind:
        section.add(Paragraph(f"Levels are compared under the {result.model_kind}."))
    rows = [{"factor": f, "chosen": d.chosen, "best level": d.best_level,
             "tied with best": ", ".join(d.tied_with_best), **_tied_costs(d, result.cost)}
            for f, d in result.factors.items()]
    section.add(table(pd.DataFrame(rows), "Per factor: the level with the highest mean "
                                          "desirability, the levels tied with it, their cost "
                                          "(mean ± sd over the level's runs), the choice."))
    section.add(*[Paragraph(reason) for reason in result.reasons])
    if result.per:
        section.add(per_level_table(result))
    goals = pd.DataFrame([{"response": r, **g} for r, g in result.goals.items()])
    section.add(table(goals, "Goals of the desirability function (weighted geometric mean)."))
    ranking = pd.DataFrame(result.ranking)
    tables["ranking"] = ranking
    section.add(table(ranking, f"The {len(ranking)} best cells by overall desirability "
                               f"({result.n_runs} runs; tie model {result.model}).",
                      marked=[i == 0 for i in range(len(ranking))]))
    return section


