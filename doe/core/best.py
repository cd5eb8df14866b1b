"""The best configuration, as typed data: what the analysis chooses, the report shows and
writes as best.json, and the final reconstruction is built with.

It lives in the core layer because it crosses two packages that do not know each other:
`analysis.selection` makes it and `reconstruct` uses its `configuration`. best.json is its
JSON form (`to_json` / `read_best`); its keys are the file format, so they stay as they are.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import DoeError


@dataclass(frozen=True)
class FactorChoice:
    """The choice for one factor: the level with the highest mean desirability, the levels the
    comparisons do not tell apart from it, the cheapest of those (`chosen`), each tied level's
    mean desirability, mean cost and its standard deviation over the level's runs (None
    without a cost column), and the reason in words (which says whether the costs tie too)."""

    best_level: str | None
    tied_with_best: list[str]
    chosen: str | None
    mean_desirability: dict[str, float]
    cost: dict[str, float | None] | None
    reason: str
    cost_sd: dict[str, float | None] | None = None


@dataclass(frozen=True)
class Best:
    """A study's best configuration, or why there is none yet (`error`, configuration None).

    `configuration`: factor → chosen level (blocks such as the image set are not chosen);
    `ranking`: the top cells, each a mapping of factor levels, mean responses and
    `desirability`; `goals`: response → goal settings; `bounds`: response → {low, high} used
    by the desirability function; `model`: the tie model's formula; `model_kind`: which model
    the tie comparisons came from, in words (anovan with fixed blocks, or a linear mixed model
    with random blocks); `n_runs`: runs used.
    """

    configuration: dict[str, str] | None
    error: str | None = None
    blocks: list[str] = field(default_factory=list)
    best_cell: dict[str, Any] = field(default_factory=dict)
    factors: dict[str, FactorChoice] = field(default_factory=dict)
    reasons: list[str] = field(default_factory=list)
    goals: dict[str, dict[str, Any]] = field(default_factory=dict)
    bounds: dict[str, dict[str, float]] = field(default_factory=dict)
    ranking: list[dict[str, Any]] = field(default_factory=list)
    alpha: float | None = None
    cost: str | None = None
    model: str | None = None
    n_runs: int = 0
    model_kind: str | None = None
    # `selection: {per: FACTOR}`: level of FACTOR → that level's own choice (configuration,
    # best_cell, n_runs, or error), in the factor's declared order
    per: dict[str, dict[str, Any]] = field(default_factory=dict)
    per_factor: str | None = None

    @classmethod
    def failed(cls, error: str) -> Best:
        return cls(configuration=None, error=error)

    def to_json(self) -> dict[str, Any]:
        """best.json's content: NaN and infinities become null (JSON has no NaN)."""
        if self.configuration is None:
            return {"configuration": None, "error": self.error}
        return _finite({
            "configuration": self.configuration, "blocks": self.blocks,
            "best_cell": self.best_cell,
            "factors": {name: choice.__dict__ for name, choice in self.factors.items()},
            "reasons": self.reasons, "goals": self.goals, "bounds": self.bounds,
            "ranking": self.ranking, "alpha": self.alpha, "cost": self.cost,
            "model": self.model, "model_kind": self.model_kind, "n_runs": self.n_runs,
            # only with `per:`, so other studies' best.json keep their keys
            **({"per": {"factor": self.per_factor, "levels": self.per}} if self.per else {})})

    def write(self, path: str | Path) -> Path:
        """Write best.json (UTF-8, indented) at `path`; returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(self.to_json(), indent=2, ensure_ascii=False) + "\n")
        return path


def _finite(value):
    if isinstance(value, dict):
        return {str(k): _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def read_configuration(path: Path, study_file) -> dict[str, str]:
    """The chosen configuration (factor → level name) from a best.json written by `doe report`.
    Raises DoeError naming the file when it is missing or holds no configuration."""
    if not path.exists():
        raise DoeError(f"no best configuration yet ({path} is missing): run `doe report "
                       f"{study_file}` first, or pass --config FACTOR=LEVEL,…")
    try:
        chosen = json.loads(path.read_text())["configuration"]
        return {str(k): str(v) for k, v in chosen.items()}
    except (ValueError, KeyError, TypeError, AttributeError):
        raise DoeError(f"{path} has no 'configuration'; run `doe report` again") from None
