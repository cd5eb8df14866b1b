"""A study's design: which cells of its candidate grid (every cell the constraints allow) are run.

`choose_cells` is what `doe.core.grid` calls for a fixed `design:` other than `full` (through
`doe.design.sequential`, which registers the chooser with `doe.core.registry`).
`describe_design` measures what the reduction costs (efficiencies against the full grid,
aliases of a fraction); `augment_cells` picks cells to add to a design that has (partly) run.

Cells are dicts factor -> level name, in declared factor order. A design never holds a cell
twice: a run's result is a function of its cell and seed, so a repeated cell would repeat a run
that is already known (replicates, with their own seeds, come from `replicates:` as before).

Blocks. When the study's SET factor is in the design, an optimal design is built as the same
sub-design in every block: the D-optimal choice of runs // b cells over the other factors (the
model with SET removed from every term), crossed with every SET level. Each block then holds the
same cells, so block effects are orthogonal to the other factors and every interaction with SET
is estimable whenever the term without SET is. For a model in which every term may interact
with the block this product design is D-optimal for blocks of equal size; for a model with SET
as a main effect only it is not always, but it keeps the sets balanced, which is the point.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from doe.core.grid import design_cells, iter_cells, matches
from doe.core.placed import PLACED, cell_replicates

from .contrasts import level_contrast, width_ratio
from .errors import DesignError
from .fractional import Fraction, fraction_from_generators, fraction_from_resolution
from .model import ModelMatrix, Term, model_matrix, parse_terms
from .optimal import Efficiencies, efficiencies, optimal_design
from .placement import min_distance, placed_rows, placement_notes

Cell = dict[str, str]


@dataclass(frozen=True)
class StudyDesign:
    """A study's design measured against its candidate grid.

    `cells`: the chosen cells (augmented ones included); `candidates`: every cell the
    constraints allow; `efficiencies`: D/A/G of the chosen cells relative to all candidates for
    `model` (None when the full grid cannot estimate it); `fraction`: the regular fraction of a
    `fractional` design; `block`: the factor kept balanced; `notes`: plain sentences;
    `min_distance`: a space-filling or response-surface design's smallest distance between
    points in the unit cube of the continuous factors' coded ranges; `runs`: the number of
    runs (cells times their replicates; a response surface repeats its centre)."""

    type: str
    cells: list[Cell]
    candidates: list[Cell]
    factors: list[str]
    model: object
    n_params: int
    efficiencies: Efficiencies | None
    fraction: Fraction | None = None
    block: str | None = None
    notes: list[str] = field(default_factory=list)
    min_distance: float | None = None
    runs: int = 0


def model_factors(study) -> list[str]:
    """Factors that vary (two or more levels), in declared order."""
    return [name for name, factor in study.factors.items() if len(factor.levels) > 1]


def cells_model(study, cells: list[Cell], model, factors: list[str] | None = None) -> ModelMatrix:
    """Model matrix (len(cells), p) of `cells` for `model` over `factors`: categorical factors
    sum-to-zero coded, continuous ones in coded units (low -1, high +1; `quadratic` adds their
    squares)."""
    factors = model_factors(study) if factors is None else factors
    continuous = tuple(f for f in factors if study.factors[f].is_continuous)
    terms = parse_terms(model, factors, numeric=continuous)
    rows = pd.DataFrame(cells, columns=list(study.factors))
    for name in continuous:
        rows[name] = rows[name].map(study.factors[name].coded).astype(float)
    levels = {name: study.factors[name].level_names for name in factors if name not in continuous}
    return model_matrix(rows, terms, levels)


def _error(study, key: tuple, error: Exception):
    return study.error(("design",) + key, str(error))


def study_fraction(study) -> Fraction:
    """The regular fraction the `design:` names (factors in declared order)."""
    design = study.spec.design
    factors = list(study.factors)
    try:
        if design.generators is not None:
            return fraction_from_generators(factors, dict(design.generators))
        return fraction_from_resolution(factors, design.resolution)
    except DesignError as error:
        raise _error(study, ("generators" if design.generators else "resolution",), error) \
            from None


def _fraction_cells(study, candidates: list[Cell]) -> list[Cell]:
    fraction = study_fraction(study)
    names = {name: study.factors[name].level_names for name in fraction.factors}
    wanted = {tuple(names[f][(sign + 1) // 2] for f, sign in zip(fraction.factors, run))
              for run in fraction.runs}  # -1 -> first level, +1 -> second
    chosen = [cell for cell in candidates if tuple(cell.values()) in wanted]
    if len(chosen) < len(wanted):
        raise study.error(("design",), f"the constraints remove {len(wanted) - len(chosen)} of "
                          f"the fraction's {len(wanted)} runs; a regular fraction needs them all")
    return chosen


def _keep_rows(study, candidates: list[Cell], conditions) -> list[int]:
    return [i for i, cell in enumerate(candidates)
            if any(matches(cell, {k: v for k, v in c.items()}) for c in conditions)]


def _optimal_rows(study, candidates: list[Cell], runs: int, model, factors, keep) -> list[int]:
    """Indices into `candidates` of a D-/I-optimal choice of `runs` distinct cells."""
    design = study.spec.design
    if runs > len(candidates):
        raise study.error(("design", "runs"), f"the constraints leave {len(candidates)} "
                          f"candidate cells, fewer than the {runs} runs asked for")
    try:
        X = cells_model(study, candidates, model, factors).X
        chosen = optimal_design(X, runs, criterion=design.criterion, seed=design.seed,
                                keep=_keep_rows(study, candidates, keep), repeats=False)
    except DesignError as error:
        raise _error(study, ("runs",), error) from None
    return sorted(set(int(i) for i in chosen.rows))


def block_factor(study, factors: list[str]) -> str | None:
    """The SET-role factor when it is in the design (the blocks to keep balanced)."""
    block = study.factor_for_role("SET")
    return block.name if block is not None and block.name in factors else None


def _within_block_model(study, model, factors: list[str], block: str) -> list[str]:
    """Every term of `model` with the block factor removed (intercept-only terms dropped), as
    ``A*B`` strings (``X*X``: the square of a continuous factor)."""
    continuous = tuple(f for f in factors if study.factors[f].is_continuous)
    terms = parse_terms(model, factors, numeric=continuous)
    inner = [tuple(f for f in term if f != block) for term in terms]
    return ["*".join(term) for term in dict.fromkeys(term for term in inner if term)]


def _blocked_cells(study, candidates: list[Cell], runs: int, model, factors, block) -> list[Cell]:
    levels = study.factors[block].level_names
    inner = [f for f in factors if f != block]
    present = {}
    for cell in candidates:
        present.setdefault(tuple((f, cell[f]) for f in study.factors if f != block),
                           set()).add(cell[block])
    common = [dict(key) for key, seen in present.items() if len(seen) == len(levels)]
    if any(block in condition for condition in study.spec.design.keep):
        raise study.error(("design", "keep"), f"every block holds the same cells, so `keep` "
                          f"names no {block} level")
    terms = _within_block_model(study, model, factors, block)
    per_block = runs // len(levels)
    if per_block > len(common):
        raise study.error(("design", "runs"), f"every {block} block holds the same cells, and "
                          f"only {len(common)} cells exist in all {len(levels)} blocks: fewer "
                          f"than the {per_block} runs per block asked for")
    rows = _optimal_rows(study, common, per_block, terms, inner, study.spec.design.keep)
    picked = {tuple(common[i].items()) for i in rows}
    return [cell for cell in candidates
            if tuple((f, cell[f]) for f in study.factors if f != block) in picked]


def choose_cells(study, candidates: list[Cell]) -> list[Cell]:
    """The cells a `fractional`, `optimal`, `space_filling` or `response_surface` design runs,
    in candidate (grid) order."""
    design = study.spec.design
    if design.type == "fractional":
        return _fraction_cells(study, candidates)
    factors = model_factors(study)
    if design.type in PLACED:
        try:
            rows = placed_rows(study, candidates, block_factor(study, factors)).rows
        except DesignError as error:
            raise _error(study, (), error) from None
        return [candidates[i] for i in rows]
    if design.runs > len(candidates):
        raise study.error(("design", "runs"), f"the constraints leave {len(candidates)} "
                          f"candidate cells, fewer than the {design.runs} runs asked for")
    _check_budget(study, candidates, factors)
    block = block_factor(study, factors)
    if block is not None:
        return _blocked_cells(study, candidates, design.runs, design.model, factors, block)
    rows = _optimal_rows(study, candidates, design.runs, design.model, factors, design.keep)
    return [candidates[i] for i in rows]


def _check_budget(study, candidates: list[Cell], factors: list[str]) -> None:
    design = study.spec.design
    try:
        p = cells_model(study, candidates[:1], design.model, factors).n_params
    except DesignError as error:
        raise _error(study, ("model",), error) from None
    if design.runs < p:
        raise study.error(("design", "runs"), f"a budget of {design.runs} runs is smaller than "
                          f"the {p} parameters of the model {design.model!r}")


def design_model(design):
    """The model a design is measured for: its `model`, or the quadratic for a response
    surface whose `model` is not given."""
    if design.type == "response_surface" and "model" not in design.model_fields_set:
        return "quadratic"
    return design.model


def run_counts(study, cells: list[Cell]) -> np.ndarray:
    """Runs (seeds) of each cell (len(cells),) int: replicates, a response surface's centre
    `center` times that."""
    return np.array([cell_replicates(study, cell) for cell in cells], dtype=int)


def describe_design(study, model=None) -> StudyDesign:
    """The study's design (augmented cells included) and its efficiencies for `model`
    (default: the design's model) relative to every candidate cell."""
    design = study.spec.design
    model = design_model(design) if model is None else model
    candidates, cells = list(iter_cells(study)), design_cells(study)
    factors = model_factors(study)
    notes, effs, p = [], None, 0
    try:
        full = cells_model(study, candidates, model, factors)
        p = full.n_params
        effs = efficiencies(cells_model(study, cells, model, factors).X, full.X)
    except DesignError as error:
        notes.append(f"No efficiencies for model {model!r}: {error}.")
    fraction = study_fraction(study) if design.type == "fractional" else None
    block = block_factor(study, factors) if design.type in ("optimal", "sequential") + PLACED \
        else None
    if block is not None and design.type == "optimal" and \
            design.runs % len(study.factors[block].levels):
        notes.append(f"The budget of {design.runs} runs is not a multiple of the "
                     f"{len(study.factors[block].levels)} {block} blocks; each block gets "
                     f"{design.runs // len(study.factors[block].levels)}.")
    spread = None
    if design.type in PLACED:
        notes = placement_notes(study) + _moved_note(study, candidates, block) + notes
        spread = min_distance(study)
    if study.spec.augment:
        notes.append(f"{len(study.spec.augment)} cells were added by `doe augment`.")
    return StudyDesign(design.type, cells, candidates, factors, model, p, effs, fraction,
                       block, notes, spread, int(run_counts(study, cells).sum()))


def _moved_note(study, candidates: list[Cell], block: str | None) -> list[str]:
    moved = placed_rows(study, candidates, block).moved
    return [f"{moved} design points were moved to the nearest cell the constraints allow (a "
            f"method parameter, for instance, is pinned for the other methods)."] if moved else []


def augment_cells(study, runs: int | None, model=None, foldover: bool = False,
                  among=None) -> list[Cell]:
    """Cells to add to the study's current design: `runs` D-optimal ones given the cells already
    in it (none of which is repeated or dropped), or the full foldover of a two-level design
    (every factor switched to its other level). With a SET factor the cells are added in
    whole blocks (`runs` // b new cells over the other factors, each in every block), so the
    sets stay balanced. `among`: a test a candidate cell must pass (a sequential design's
    rounds draw only from the levels still undecided)."""
    current = design_cells(study)
    taken = {tuple(cell.items()) for cell in current}
    candidates = [c for c in iter_cells(study) if tuple(c.items()) not in taken]
    if foldover:
        return _foldover_cells(study, current, taken)
    if not candidates:
        raise DesignError("every candidate cell is already in the design: nothing to add")
    candidates = [c for c in candidates if among is None or among(c)]
    if not candidates:
        raise DesignError("no cell outside the design is left at the levels asked for")
    model = design_model(study.spec.design) if model is None else model
    factors = model_factors(study)
    block = block_factor(study, factors)
    if block is not None:
        return _blocked_augment(study, current, taken, runs, model, block, among)
    if runs > len(candidates):
        raise DesignError(f"only {len(candidates)} candidate cells are not in the design yet, "
                          f"fewer than the {runs} runs asked for")
    existing = cells_model(study, current, model, factors).X
    X = cells_model(study, candidates, model, factors).X
    chosen = optimal_design(X, runs, existing=existing, seed=study.spec.design.seed,
                            repeats=False)
    return [candidates[i] for i in sorted(set(int(i) for i in chosen.rows))]


def comparison_widths(study, result: StudyDesign) -> dict[str, float]:
    """Per categorical factor of the design's model: how much wider the comparisons of two of
    its levels are with the design's runs than they would be with every cell of the full grid
    (`result.candidates`), at the same error variance (mean over the pairs of levels). A tie
    between levels under a ratio well above 1 may come from the design's size."""
    model, factors = result.model, result.factors
    try:
        grid = cells_model(study, result.candidates, model, factors)
        runs = replicate_rows(cells_model(study, result.cells, model, factors).X,
                              run_counts(study, result.cells))
    except DesignError:
        return {}
    full = replicate_rows(grid.X, run_counts(study, result.candidates))
    widths = {}
    for name in factors:
        if study.factors[name].is_continuous or (name,) not in grid.terms:
            continue
        at = np.array([cell[name] for cell in result.candidates])
        levels = study.factors[name].level_names
        rows = [level_contrast(grid.X, at, a, b) for i, a in enumerate(levels)
                for b in levels[i + 1:]]
        rows = [row for row in rows if row is not None]
        ratio = width_ratio(runs, full, np.array(rows)) if rows else np.nan
        if np.isfinite(ratio):
            widths[name] = ratio
    return widths


def _blocked_augment(study, current: list[Cell], taken: set, runs: int, model,
                     block: str, among=None) -> list[Cell]:
    """`runs` // b cells added in every one of the b blocks: the D-optimal choice, for the model
    with the block removed from every term, of cells over the other factors that no block
    holds yet, given the design's cells. Each block then gains the same cells, so the blocks
    stay balanced. The design's rows are weighted 1/b: a new cell enters b times (once per
    block) just as every cell of a balanced design does, so both are on one scale."""
    levels = study.factors[block].level_names
    per_block = runs // len(levels)
    if per_block < 1:
        raise DesignError(f"cells are added to all {len(levels)} {block} blocks at once, so "
                          f"--runs needs at least {len(levels)}")
    fresh = [cell for cell in _fresh_inner_cells(study, taken, block)
             if among is None or among(cell)]
    if per_block > len(fresh):
        raise DesignError(f"only {len(fresh)} cells can still be added to every {block} block, "
                          f"fewer than the {per_block} per block that {runs} runs ask for")
    factors = model_factors(study)
    terms, inner = _within_block_model(study, model, factors, block), \
        [f for f in factors if f != block]
    existing = cells_model(study, current, terms, inner).X / np.sqrt(len(levels))
    X = cells_model(study, fresh, terms, inner).X
    chosen = optimal_design(X, per_block, existing=existing, seed=study.spec.design.seed,
                            repeats=False)
    return [_in_block(study, fresh[i], block, level)
            for i in sorted(set(int(i) for i in chosen.rows)) for level in levels]


def _in_block(study, inner: Cell, block: str, level: str) -> Cell:
    return {name: level if name == block else inner[name] for name in study.factors}


def _fresh_inner_cells(study, taken: set, block: str) -> list[Cell]:
    """Cells over the factors other than `block` (grid order) that the constraints allow in
    every block and that no block holds yet."""
    levels = study.factors[block].level_names
    allowed = {tuple(cell.items()) for cell in iter_cells(study)}
    fresh, seen = [], set()
    for cell in iter_cells(study):
        inner = {f: v for f, v in cell.items() if f != block}
        key = tuple(inner.items())
        if key in seen:
            continue
        seen.add(key)
        keys = [tuple(_in_block(study, inner, block, level).items()) for level in levels]
        if all(k in allowed and k not in taken for k in keys):
            fresh.append(inner)
    return fresh


def _foldover_cells(study, current: list[Cell], taken: set) -> list[Cell]:
    for name, factor in study.factors.items():
        if len(factor.levels) != 2:
            raise DesignError(f"a foldover switches two-level factors; {name} has "
                              f"{len(factor.levels)} levels")
    allowed = {tuple(c.items()) for c in iter_cells(study)}
    other = {name: factor.level_names for name, factor in study.factors.items()}
    folded = []
    for cell in current:
        mirror = {f: other[f][1 - other[f].index(level)] for f, level in cell.items()}
        key = tuple(mirror.items())
        if key not in taken and key in allowed:
            taken.add(key)
            folded.append(mirror)
    if not folded:
        raise DesignError("the foldover adds no cell that is not in the design already")
    return folded


def term_correlations(study, result: StudyDesign) -> tuple[list[str], np.ndarray]:
    """Absolute correlations (q, q) between the model's columns (intercept left out) over the
    design's cells, with the column names: 0 off the diagonal for an orthogonal design, 1 for
    aliased columns. A column constant over the design gets correlation 0 (nothing to relate)."""
    model = cells_model(study, result.cells, result.model, result.factors)
    X = model.X[:, 1:] - model.X[:, 1:].mean(axis=0)
    norms = np.linalg.norm(X, axis=0)
    safe = np.where(norms > 0, norms, 1.0)
    corr = np.abs((X.T @ X) / np.outer(safe, safe))
    corr[norms == 0, :] = corr[:, norms == 0] = 0.0
    return list(model.names[1:]), corr


def efficiency_table(result: StudyDesign) -> list[tuple[str, float]]:
    """(label, value) rows for printing: D, A, G efficiencies."""
    effs = result.efficiencies
    return [] if effs is None else [("D", effs.D), ("A", effs.A), ("G", effs.G)]


def replicate_rows(X: np.ndarray, replicates) -> np.ndarray:
    """The model matrix of every run: each cell's row once per replicate (`replicates`: one
    count for all cells, or one per cell)."""
    return np.repeat(X, replicates, axis=0)

