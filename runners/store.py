"""Results on disk: one small Parquet file per run, written atomically, assembled on demand.

Many workers never write the same file (each run has its own, named by its id), and a file only
appears once complete (temp file + rename), so a study killed at any moment resumes with no run
lost, none duplicated and no corrupt file.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from doe.core.atomic import atomic_file
from doe.core.paths import cache_dir, results_dir

# the `cost_basis` of rows stored before it existed: they charged a shared enhanced image only
# to the run that made it (runs now record "own+shared")
LEGACY_COST_BASIS = "legacy"


def result_path(output: Path, run_id: str) -> Path:
    return results_dir(output) / f"{run_id}.parquet"


def write_result(output: Path, row: dict) -> Path:
    path = result_path(output, row["run_id"])
    # ".tmp": the folder is read by globbing *.parquet, which must never see a partial file
    with atomic_file(path, suffix=".tmp") as temp:
        pq.write_table(pa.Table.from_pylist([row]), temp)
    return path


def remove_stale_temp(output: Path) -> None:
    """Temp files of a writer killed mid-write (the result itself is recomputed): results, and
    the hidden temp names atomic writes use in the shared caches. Only while no run writes."""
    for temp in results_dir(output).glob(".*.tmp"):
        temp.unlink(missing_ok=True)
    for temp in cache_dir(output).rglob(".*"):
        if temp.is_file():
            temp.unlink(missing_ok=True)


def stored_statuses(output: Path) -> dict[str, str]:
    """run id → status of every stored result (reads only the status column)."""
    return stored_state(output)[0]


# Results stored before runs extracted at the prepared image size, with 16384 SIFT detections
# by default, hold no `extraction_max_image_size`. pycolmap's defaults bounded them where the
# images were over 3200 px (silently downscaled) or a run found 8192 detections in an image
# (the old cap; it keeps at least 8192 keypoints, so a mean under half of it is taken to be
# clear of it). Those results would not be what the same run computes now: they are re-run.
# The others keep their result; their run ids never changed.
_OLD_RESIZE_PX, _OLD_CAP_MEAN = 3200, 4096


def bounded_by_old_defaults(row: dict) -> bool:
    """True for a stored result that pycolmap's old extraction defaults bounded (see above)."""
    if row.get("extraction_max_image_size") is not None or row.get("status") not in (
            "ok", "no-model"):
        return False
    size = max(float(row.get("width") or 0), float(row.get("height") or 0))
    features = float(row.get("mean_features") or 0)
    return size > _OLD_RESIZE_PX or features >= _OLD_CAP_MEAN


def stale_results(output: Path) -> set[str]:
    """Run ids whose stored result the old extraction defaults bounded: to run again."""
    return stored_state(output)[1]


def stored_state(output: Path) -> tuple[dict[str, str], set[str]]:
    """(run id → status, the stale run ids) of the stored results, reading each file once:
    its status, and for a result stored before `extraction_max_image_size` existed the few
    columns that say whether the old defaults bounded it."""
    statuses, stale = {}, set()
    for path in sorted(results_dir(output).glob("*.parquet")):
        names = pq.read_schema(path).names
        # a stereo run (its coverage column) extracts no features: no old default bounded it
        current = "extraction_max_image_size" in names or "coverage_pct" in names
        wanted = ["status"] if current else \
            [c for c in ("status", "width", "height", "mean_features") if c in names]
        row = pq.read_table(path, columns=wanted).to_pylist()[0]
        statuses[path.stem] = row["status"]
        if bounded_by_old_defaults(row):
            stale.add(path.stem)
    return statuses, stale


def read_results(output: Path) -> pd.DataFrame:
    """Every stored run result as one table (one row per run id)."""
    paths = sorted(results_dir(output).glob("*.parquet"))
    if not paths:
        return pd.DataFrame()
    table = pd.concat([pq.read_table(p).to_pandas() for p in paths], ignore_index=True)
    return mark_cost_basis(table)


def mark_cost_basis(table: pd.DataFrame) -> pd.DataFrame:
    """Rows stored before costs counted shared enhancement (no `cost_basis`) say so: their
    `wall_time_s` / `cpu_time_s` charged an enhanced image only to the run that made it, and
    what the others saved was not recorded, so they cannot be recomputed. They are kept (their
    run ids are unchanged, so they are never re-run) and marked "legacy"."""
    basis = table["cost_basis"] if "cost_basis" in table else \
        pd.Series(None, index=table.index, dtype=object)
    return table.assign(cost_basis=basis.astype(object).fillna(LEGACY_COST_BASIS))


def study_table(study, runs) -> pd.DataFrame:
    """One row per run of the current grid: its factor levels joined to its stored result.

    Levels come from the grid, not the stored row: two cells with the same content share one
    result, and a renamed level keeps its result.
    """
    stored = read_results(study.output)
    grid = pd.DataFrame([{"run_id": r.run_id, **r.levels, "replicate": r.replicate}
                         for r in runs])
    if stored.empty:
        return grid.assign(status="pending")
    metrics = stored.drop(columns=[c for c in stored.columns if c in grid.columns and
                                   c != "run_id"])
    table = grid.merge(metrics, on="run_id", how="left")
    table["status"] = table["status"].fillna("pending")
    return table
