"""Confirmation: the chosen configuration's final model against a baseline's.

`doe reconstruct --against` builds a second final model with another configuration (by default
each factor's first level, normally the untreated images) and sets the two side by side, so the
deliverable itself shows whether the study's choice pays off. The baseline is built into
OUT/against/<its plan key>: its own folder, hence its own stage records, so neither model's
cache can be taken for the other's. OUT/against.json names the folder for the report.
"""

from __future__ import annotations

import json
from pathlib import Path

from doe.core.errors import DoeError

from .stages import write_text_atomic

BASELINE = "baseline"
AGAINST = "against"
RECORD = "against.json"

# Rows of the comparison: (summary key, label, True when more is better). Images per block come
# first (block rows are added by comparison_rows), accuracy last.
METRICS = (
    ("registered_images", "images oriented", True),
    ("sparse_points", "sparse points", True),
    ("dense_points", "dense points", True),
    ("mesh_faces", "mesh faces", True),
    ("surface_median_mm", "dense cloud to the true surface: median (mm)", False),
    ("surface_p90_mm", "dense cloud to the true surface: 90th percentile (mm)", False),
    ("surface_within_pct", "dense points within 1 % of the extent of it (%)", True),
    ("mesh_surface_median_mm", "mesh vertices to the true surface: median (mm)", False),
)


def baseline_levels(study) -> dict[str, str]:
    """Each factor's first level (the set factor left out): the study's own reference point."""
    return {name: factor.level_names[0] for name, factor in study.factors.items()
            if factor.role != "SET"}


def against_config(study, against):
    """--against's value as a configuration for make_plan: 'baseline' (or an empty flag) is
    each factor's first level; anything else is a --config string, validated there."""
    if against in (None, "", BASELINE):
        return baseline_levels(study)
    return against


def check_distinct(chosen: dict, baseline: dict) -> None:
    """Comparing a configuration with itself would confirm nothing: say so before any work."""
    if chosen == baseline:
        text = ",".join(f"{k}={v}" for k, v in baseline.items())
        raise DoeError(f"--against: the chosen configuration is the baseline itself ({text}); "
                       f"name another, e.g. --against \"{text}\" with --config set to the choice")


def against_folder(out: Path, key: str) -> Path:
    return Path(out) / AGAINST / key


def write_record(out: Path, levels: dict, folder: Path) -> None:
    """OUT/against.json: the baseline's levels and its folder (relative: the output folder can
    be moved as a whole)."""
    write_text_atomic(Path(out) / RECORD, json.dumps(
        {"levels": levels, "folder": str(Path(folder).relative_to(out))}, indent=1) + "\n")


def forget_record(out: Path) -> None:
    """A build without a baseline drops OUT/against.json, so that the report does not set the
    model beside a comparison made for an earlier build of it (the baseline's folder stays:
    the next --against finds its stages done)."""
    (Path(out) / RECORD).unlink(missing_ok=True)


def read_record(out: Path) -> Path | None:
    """The baseline's folder named in OUT/against.json, or None without one."""
    try:
        record = json.loads((Path(out) / RECORD).read_text())
    except (OSError, ValueError):
        return None
    folder = Path(out) / record["folder"]
    return folder if (folder / "stages" / "sparse.json").exists() else None


def _block_images(summary: dict) -> list[int]:
    """Images oriented per block: every block's when SfM split them, else the one model's."""
    blocks = summary.get("blocks") or []
    if blocks:
        return [b["images"] for b in blocks]
    return [summary["registered_images"]] if summary.get("registered_images") else []


def gain_pct(chosen, baseline) -> float | None:
    """Relative change of the chosen model over the baseline (%); None when either is missing
    or the baseline is 0 (a gain over nothing has no size)."""
    if chosen is None or baseline is None or baseline == 0:
        return None
    return 100.0 * (chosen - baseline) / baseline


def _row(label: str, chosen, baseline, more_is_better: bool) -> dict:
    gain = gain_pct(chosen, baseline)
    better = None
    if chosen is not None and baseline is not None and chosen != baseline:
        better = "chosen" if (chosen > baseline) == more_is_better else "baseline"
    return {"": label, "chosen": chosen, "baseline": baseline, "gain_pct": gain,
            "better": better or ("equal" if chosen == baseline else None)}


def comparison_rows(chosen: dict, baseline: dict) -> list[dict]:
    """One row per quantity of two summaries (reconstruct.summary): label, chosen, baseline,
    gain_pct (chosen over baseline) and which is better ('chosen', 'baseline', 'equal' or None
    when one is missing). Rows neither model has are left out; accuracy rows appear only
    where a reference exists."""
    rows = []
    per_block = _block_images(chosen), _block_images(baseline)
    if max(map(len, per_block)) > 1:   # one block each: the "images oriented" row says it
        for i in range(max(map(len, per_block))):
            pick = [b[i] if i < len(b) else None for b in per_block]
            rows.append(_row(f"images oriented in block_{i + 1}", *pick, True))
    for key, label, more in METRICS:
        if chosen.get(key) is not None or baseline.get(key) is not None:
            rows.append(_row(label, chosen.get(key), baseline.get(key), more))
    return rows


def format_gain(gain: float | None) -> str:
    # whole per cents, as int: a change of -0.3 % reads +0 %, not -0 %
    return "" if gain is None else f"{round(gain):+d} %"
