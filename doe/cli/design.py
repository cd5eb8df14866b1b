"""Commands about a study's design before (and between) runs: design, augment."""

from __future__ import annotations

import json
import math

import click
import numpy as np

from doe.design.cells import StudyDesign, augment_cells, cells_model, replicate_rows, run_counts
from doe.design.errors import DesignError
from doe.design.power import f_test_power, main_effect_power
from doe.design.sequential import describe_study_design, study_widths

from ..core.errors import DoeError
from ..core.study import load_study
from ..core.yamlio import append_to_list


def _model_option(func):
    return click.option("--model", default=None,
                        help="model to measure the design for (default: the design's model): "
                             "linear, interaction, full, an order k, or terms like A,B,A*B")(func)


def _parse_model(text: str | None):
    if text is None:
        return None
    if text.isdigit():
        return int(text)
    return [t.strip() for t in text.split(",")] if "," in text or "*" in text else text


def roman(value: int | None) -> str | None:
    """A resolution in Roman numerals as FrF2 and Box, Hunter & Hunter write it (5 -> "V");
    None (a full factorial: no defining word) stays None."""
    if value is None:
        return None
    value, out = int(value), ""
    for number, letters in ((1000, "M"), (900, "CM"), (500, "D"), (400, "CD"), (100, "C"),
                            (90, "XC"), (50, "L"), (40, "XL"), (10, "X"), (9, "IX"), (5, "V"),
                            (4, "IV"), (1, "I")):
        count, value = divmod(value, number)
        out += letters * count
    return out


def _alias_lines(result: StudyDesign) -> list[str]:
    fraction = result.fraction
    if fraction is None:
        return []
    pattern = " ".join(str(n) for n in fraction.word_length_pattern)
    resolution = roman(fraction.resolution) or "none (no defining word)"
    lines = [f"Generators: {', '.join(fraction.generators)}",
             f"Defining relation: {fraction.defining_relation()}",
             f"Resolution: {resolution}; word-length pattern (A1..A{len(pattern.split())})"
             f": {pattern}", "Alias chains (up to two-factor interactions):"]
    chains = fraction.alias_chains(max_order=2)
    lines += [f"  {' = '.join(chain)}" for chain in chains] or ["  none"]
    return lines


def _power_rows(study, result: StudyDesign, effect: float, sigma: float,
                alpha: float) -> list[dict]:
    """One dict per factor with a main effect in the model: `factor`, `power`, `levels` (the
    pair compared), `df_num`, `df_den`, and `error` (why there is no power; the others None)."""
    model = cells_model(study, result.cells, result.model, result.factors)
    X = replicate_rows(model.X, run_counts(study, result.cells))
    runs = type(model)(X, model.terms, model.slices, model.names)
    rows = []
    for name in result.factors:
        if (name,) not in model.terms:
            continue
        try:
            test, pair = _factor_power(study, runs, name, effect, sigma, alpha)
        except DesignError as error:
            rows.append({"factor": name, "power": None, "levels": None, "df_num": None,
                         "df_den": None, "error": str(error)})
            continue
        rows.append({"factor": name, "power": float(test.power), "levels": pair,
                     "df_num": int(test.df_num), "df_den": int(test.df_den), "error": None})
    return rows


def _power_lines(rows: list[dict], effect: float, sigma: float, alpha: float) -> list[str]:
    lines = [f"Power to detect a difference of {effect:g} between two levels (sigma {sigma:g}, "
             f"alpha {alpha:g}, least favourable pair):"]
    for row in rows:
        if row["error"] is not None:
            lines.append(f"  {row['factor']}: no power ({row['error']})")
        else:
            lines.append(f"  {row['factor']}: {row['power']:.3f} ({row['levels']}; "
                         f"F({row['df_num']}, {row['df_den']}))")
    return lines


def _factor_power(study, runs, name, effect, sigma, alpha):
    """(Power, label of the levels compared): a categorical factor's least favourable pair of
    levels; for a continuous factor, low against high (slope effect/2 per coded unit)."""
    factor = study.factors[name]
    if not factor.is_continuous:
        power = main_effect_power(runs, name, factor.level_names, effect, sigma, alpha)
        return power.test, " vs ".join(power.levels)
    columns = runs.term_columns((name,))
    beta = np.zeros(runs.n_params)
    beta[columns] = effect / 2
    return f_test_power(runs.X, columns, beta, sigma, alpha), \
        f"{factor.range[0]:g} vs {factor.range[1]:g}, linear"


def design_lines(study, result: StudyDesign, effect, sigma, alpha) -> list[str]:
    """What `doe design` prints."""
    import pandas as pd

    runs, full = result.runs, int(run_counts(study, result.candidates).sum())
    lines = [f"Design {result.type}: {len(result.cells)} of {len(result.candidates)} cells "
             f"({runs} of {full} runs, {100 * runs / full:.0f} % of the full grid)"]
    if result.block:
        lines.append(f"Blocks: {result.block} (every block holds the same cells)")
    lines.append(f"Model {result.model!r}: {result.n_params} parameters")
    effs = result.efficiencies
    if effs is not None:
        lines.append(f"Efficiencies vs the full grid: D {effs.D:.3f}, A {effs.A:.3f}, "
                     f"G {effs.G:.3f}")
    if result.min_distance is not None:
        lines.append(f"Smallest distance between design points: {result.min_distance:.3f} "
                     f"(continuous factors' ranges scaled to the unit cube)")
    widths = study_widths(study, result) if result.type != "full" else {}
    if widths:
        lines.append("Comparisons between two levels, interval width against the full grid's "
                     "(same error variance): " + ", ".join(f"{f} x{w:.2f}"
                                                          for f, w in widths.items()))
    lines += result.notes + _alias_lines(result)
    if effect is not None:
        lines += _power_lines(_power_rows(study, result, effect, sigma, alpha), effect, sigma,
                              alpha)
    cells = pd.DataFrame(result.cells)
    counts = run_counts(study, result.cells)
    if len(set(counts)) > 1:  # a response surface's centre: say how often each cell runs
        cells["runs"] = counts
    lines += ["Runs:", cells.to_string(index=False)]
    return lines


def _number(value):
    """A float for JSON; None, NaN and infinities become null."""
    if value is None:
        return None
    number = float(value)
    return number if math.isfinite(number) else None


def design_json(study, result: StudyDesign, effect, sigma, alpha) -> dict:
    """What `doe design --json` prints (keys in `design`'s docstring)."""
    full = int(run_counts(study, result.candidates).sum())
    effs = result.efficiencies
    fraction = result.fraction
    counts = run_counts(study, result.cells)
    power = None
    if effect is not None:
        power = {"effect": float(effect), "sigma": float(sigma), "alpha": float(alpha),
                 "factors": [{**row, "power": _number(row["power"])}
                             for row in _power_rows(study, result, effect, sigma, alpha)]}
    return {
        "type": result.type,
        "n_cells": len(result.cells), "n_candidates": len(result.candidates),
        "n_runs": int(result.runs), "n_runs_full": full,
        "percent_of_full": _number(100 * result.runs / full) if full else None,
        "block": result.block,
        "model": result.model if isinstance(result.model, (str, int, type(None)))
        else [str(term) for term in result.model],
        "n_params": int(result.n_params),
        "efficiencies": None if effs is None else
        {"D": _number(effs.D), "A": _number(effs.A), "G": _number(effs.G)},
        "min_distance": _number(result.min_distance),
        "comparison_widths": {f: _number(w) for f, w in study_widths(study, result).items()},
        "notes": list(result.notes),
        "generators": None if fraction is None else list(fraction.generators),
        "defining_relation": None if fraction is None else fraction.defining_relation(),
        "resolution": None if fraction is None or fraction.resolution is None
        else int(fraction.resolution),
        "resolution_roman": None if fraction is None else roman(fraction.resolution),
        "word_length_pattern": None if fraction is None
        else [int(n) for n in fraction.word_length_pattern],
        "alias_chains": None if fraction is None
        else [list(chain) for chain in fraction.alias_chains(max_order=2)],
        "power": power,
        "cells": [{**cell, "runs": int(n)} for cell, n in zip(result.cells, counts)],
    }


@click.command()
@click.argument("study", type=click.Path(dir_okay=False))
@_model_option
@click.option("--effect", type=click.FloatRange(min=0, min_open=True), default=None,
              help="smallest difference between two levels worth detecting (response units)")
@click.option("--sigma", type=click.FloatRange(min=0, min_open=True), default=None,
              help="run-to-run standard deviation of the response (with --effect)")
@click.option("--alpha", type=click.FloatRange(0, 1, min_open=True, max_open=True),
              default=0.05, show_default=True, help="significance level of the power")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object")
def design(study, model, effect, sigma, alpha, as_json):
    """Print the design's runs, its size and efficiencies against the full grid, the alias
    structure of a fraction, and (with --effect and --sigma) the power per factor.

    \b
    --json prints one object with these keys (null where the text shows nothing):
      type, n_cells, n_candidates, n_runs, n_runs_full, percent_of_full, block,
      model, n_params, efficiencies {D, A, G}, min_distance, comparison_widths
      {factor: width of a two-level comparison against the full grid's}, notes [str],
      generators [str], defining_relation, resolution (int), resolution_roman
      ("IV"), word_length_pattern [A1..Ak], alias_chains [[effect, ...]],
      power {effect, sigma, alpha, factors [{factor, power, levels, df_num,
      df_den, error}]}, cells [{factor: level, ..., runs}].
    """
    if (effect is None) != (sigma is None):
        raise DoeError("--effect and --sigma go together")
    loaded = load_study(study)
    try:
        result = describe_study_design(loaded, _parse_model(model))
        if as_json:
            click.echo(json.dumps(design_json(loaded, result, effect, sigma, alpha)))
        else:
            click.echo("\n".join(design_lines(loaded, result, effect, sigma, alpha)))
    except DesignError as error:
        raise DoeError(f"--model: {error}") from None


@click.command()
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--runs", "-n", type=click.IntRange(min=1), default=None,
              help="number of cells to add, chosen D-optimally given the design's cells")
@_model_option
@click.option("--foldover", is_flag=True, help="add the full foldover of a two-level design")
def augment(study, runs, model, foldover):
    """Add cells to the study's design, written to its `augment:` list (other lines untouched);
    `doe run` then runs only the new ones."""
    if (runs is None) == (not foldover):
        raise DoeError("give --runs N, or --foldover")
    loaded = load_study(study)
    if loaded.spec.design.type == "sequential":
        raise DoeError(f"doe augment: {study} has a sequential design, which adds its own "
                       f"rounds as `doe run` goes; augment a fixed design")
    try:
        cells = augment_cells(loaded, runs, _parse_model(model), foldover=foldover)
    except DesignError as error:
        raise DoeError(f"doe augment: {error}") from None
    append_to_list(loaded.file, "augment", cells)
    load_study(study)  # the edited file must still validate
    click.echo(f"Added {len(cells)} cells to {loaded.file} (augment:); `doe run` runs them.")


COMMANDS = [design, augment]
