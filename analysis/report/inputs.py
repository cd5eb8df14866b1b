"""What a report is made from: the results table plus the parts of the study that describe it.

`ReportInput` holds plain data (no image sets, no file system), so a report can be built from a
table made in code (tests, the benchmark) as well as from a study on disk (`from_study`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from doe.core.grid import expand, iter_cells
from doe.core.responses import ACCURACY_RESPONSES, default_responses
from doe.core.schema import AnalysisSpec, SelectionSpec
from doe.design.cells import StudyDesign, run_counts, term_correlations
from doe.design.sequential import (Round, budget, describe_study_design, read_record,
                                   study_widths)
from runners.store import study_table

DEFAULT_ANALYSIS = "all factors"


@dataclass
class ReportInput:
    name: str
    table: pd.DataFrame                 # one row per grid run (runners.store.study_table)
    factors: dict[str, list[str]]       # factor → level names, in declared order
    roles: dict[str, str] = field(default_factory=dict)  # factor → EN / PYR / CH / SET / other
    analyses: list[AnalysisSpec] = field(default_factory=list)
    selection: SelectionSpec = field(default_factory=SelectionSpec)
    replicates: int = 1
    constraints: list[str] = field(default_factory=list)
    sets: list[dict] = field(default_factory=list)  # name, kind, images, ground_truth
    description: str | None = None
    output: Path | None = None        # the study's output folder (for the final model)
    study_file: Path | None = None    # the study file, as the user named it
    design: StudyDesign | None = None  # a design other than the full grid (or augmented)
    ranges: dict[str, tuple[float, float]] = field(default_factory=dict)  # continuous factors
    active: dict[str, dict[str, str]] = field(default_factory=dict)  # where each one acts
    correlations: tuple[list[str], np.ndarray] | None = None  # model columns, |corr| (q, q)
    # a design other than the full grid: factor -> its comparisons' width against the full
    # grid's at one error variance (doe.design.cells.comparison_widths)
    widths: dict[str, float] = field(default_factory=dict)
    # a sequential design: its rounds, why it stopped (None while it goes on), the full grid's runs
    rounds: list[Round] = field(default_factory=list)
    stopped: str | None = None
    budget: int = 0
    grid_runs: int = 0

    @property
    def set_factor(self) -> str | None:
        return next((f for f, role in self.roles.items() if role == "SET"), None)

    def declared_analyses(self) -> list[AnalysisSpec]:
        """The study's analyses, or one over every factor with the default responses."""
        if self.analyses:
            return list(self.analyses)
        return [AnalysisSpec(name=DEFAULT_ANALYSIS, factors=list(self.factors),
                             responses=table_default_responses(self.table),
                             description="No analysis is declared in the study: every factor, "
                                         "the default responses.")]


def table_default_responses(table: pd.DataFrame) -> list[str]:
    """The default responses, plus pose accuracy when some run of `table` measured it against
    ground truth."""
    measured = any(c in table.columns and pd.to_numeric(table[c], errors="coerce").notna().any()
                   for c in ACCURACY_RESPONSES)
    return list(default_responses(measured, stereo="points_per_100px" in table.columns))


def _constraint_text(constraint) -> str:
    def levels(mapping):
        return ", ".join(f"{k} = {v if not isinstance(v, list) else ' or '.join(map(str, v))}"
                         for k, v in mapping.items())
    if constraint.exclude:
        text = f"runs with {levels(constraint.exclude)} are left out"
    else:
        text = f"when {levels(constraint.when or {})}, only {levels(constraint.then or {})}"
    return text + (f" ({constraint.reason})" if constraint.reason else "")


def _set_rows(study) -> list[dict]:
    return [{"name": name, "kind": ("synthetic" if s.is_synthetic else "folder") +
             (" stereo rig" if s.is_stereo else ""),
             "images": _image_count(s),
             "ground_truth": bool(s.ground_truth) or s.is_synthetic,
             "description": s.description or ""}
            for name, s in study.sets.items()]


def _image_count(image_set) -> int | None:
    """Images of a folder set (a stereo set's pair and sequences); a synthetic set's own
    count where it has one."""
    if image_set.is_synthetic:
        return image_set.synthetic.get("images")
    if image_set.stereo is not None:
        return image_set.stereo.image_count
    return len(image_set.images)


def _where_active(study) -> dict[str, dict[str, str]]:
    """Continuous method parameters act only on their method's runs: factor -> {EN: level}."""
    en = study.factor_for_role("EN")
    return {n: {en.name: f.levels[0].method_only} for n, f in study.factors.items()
            if f.is_continuous and f.levels[0].method_only is not None}


def from_study(study, table: pd.DataFrame | None = None) -> ReportInput:
    """A ReportInput for a loaded study; the table is read from its output folder if not given."""
    if table is None:
        table = study_table(study, expand(study))
    spec = study.spec
    design = describe_study_design(study) if spec.design.type != "full" or spec.augment else None
    return ReportInput(
        name=study.name, table=table, description=spec.description,
        factors={n: list(f.level_names) for n, f in study.factors.items()},
        roles={n: f.role for n, f in study.factors.items()}, analyses=list(spec.analyses),
        selection=spec.selection, replicates=spec.replicates,
        constraints=[_constraint_text(c) for c in spec.constraints], sets=_set_rows(study),
        output=study.output, study_file=study.file,
        design=design, correlations=term_correlations(study, design) if design else None,
        ranges={n: f.range for n, f in study.factors.items() if f.is_continuous},
        active=_where_active(study), widths=study_widths(study, design) if design else {},
        grid_runs=int(run_counts(study, list(iter_cells(study))).sum()),
        **_sequence(study))


def _sequence(study) -> dict:
    if study.spec.design.type != "sequential":
        return {}
    rounds, stopped = read_record(study)
    return {"rounds": rounds, "stopped": stopped, "budget": budget(study)}
