"""The final models of a stereo study (`doe reconstruct` on it): each object's cloud and mesh."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from doe.core.paths import reconstruction_dir

from .document import Paragraph, Section
from .formatting import table

SUMMARY = Path("stereo") / "summary.json"


def final_stereo_section(output: Path | None) -> Section | None:
    """None until `doe reconstruct` has built the stereo models."""
    path = reconstruction_dir(output) / SUMMARY if output is not None else None
    if path is None or not path.is_file():
        return None
    models = json.loads(path.read_text())
    rows = pd.DataFrame([{"set": m["set"], "water": m["clay"],
                          "configuration": ", ".join(f"{k} = {v}" for k, v in m["levels"].items()),
                          "points": m["points"], "mesh faces": m["faces"]} for m in models])
    section = Section("Final models", anchor="final-model")
    section.add(Paragraph(f"Each object's cleaned cloud under the chosen configuration and its "
                          f"Poisson mesh, in {path.parent} (a folder per set and water).", "lead"),
                table(rows, "The final clouds and meshes (doe reconstruct)."))
    return section
