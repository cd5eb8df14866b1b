"""The study's output folder: what lives where (one place for every folder name), and output
paths built from names that must stay inside it.

    OUTPUT/
      results/<run id>.parquet     one row per finished run (runners.store)
      runs/<run id>/               a run's images, log, config.json and largest model
      sets/<fingerprint>/          generated synthetic sets
      cache/fused/<key>/           fused views of a stack set (<view>.png), one folder per fusion
      cache/frames/<fingerprint>/  frames chosen from a video set's clip, with frames.json
      cache/enhanced/<key>/        enhanced images, kept while a pending run can use them
      cache/developed/<key>/       a RAW set's developed images (one folder per RAW level), likewise
      cache/features/<key>/        shared SIFT databases, likewise
      cache/image_check.json       verdicts of `doe validate` on each image, by content hash
      report/                      report.html, report.pdf, tables/*.csv, best.json
      reconstruction/<key>/        final models made by `doe reconstruct`
"""

from __future__ import annotations

from pathlib import Path

from .errors import DoeError

REPORT = "report"
BEST_JSON = "best.json"
RECONSTRUCTION = "reconstruction"


def results_dir(output: Path) -> Path:
    return Path(output) / "results"


def run_dir(output: Path, run_id: str) -> Path:
    return Path(output) / "runs" / run_id


def sets_dir(output: Path) -> Path:
    return Path(output) / "sets"


def enhanced_cache(output: Path) -> Path:
    return Path(output) / "cache" / "enhanced"


def developed_cache(output: Path) -> Path:
    return Path(output) / "cache" / "developed"


def fused_cache(output: Path) -> Path:
    return Path(output) / "cache" / "fused"


def frames_cache(output: Path) -> Path:
    return Path(output) / "cache" / "frames"


def cache_dir(output: Path) -> Path:
    return Path(output) / "cache"


def features_cache(output: Path) -> Path:
    return Path(output) / "cache" / "features"


def report_dir(output: Path) -> Path:
    return Path(output) / REPORT


def best_json(output: Path) -> Path:
    """Where `doe report` writes the chosen configuration and `doe reconstruct` reads it."""
    return report_dir(output) / BEST_JSON


def reconstruction_dir(output: Path) -> Path:
    return Path(output) / RECONSTRUCTION


def inside(output: Path, name: str) -> Path:
    """output/name, refusing names that climb out of the folder (`../x`, absolute paths)."""
    output = Path(output).resolve()
    target = (output / name).resolve()
    if target != output and output not in target.parents:
        raise DoeError(f"refusing to write {name!r} outside the output folder {output}")
    target.parent.mkdir(parents=True, exist_ok=True)
    return target


def user_target(output: Path, given: str | None, default: str) -> Path:
    """A path the user named on the command line, or `default` inside the output folder."""
    if given:
        path = Path(given)
        path.parent.mkdir(parents=True, exist_ok=True)
        return path
    return inside(output, default)
