"""Run status: how far the study is, and why runs failed."""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from .document import Paragraph, Section
from .formatting import plural, table

STATUSES = ("ok", "no-model", "failed", "timeout", "pending")
NO_REASON = {"no-model": "SfM ran but built no model (too few images registered)",
             "failed": "no error message was recorded", "timeout": "the run hit its time limit"}


@dataclass
class Progress:
    total: int
    done: int
    counts: dict[str, int]

    @property
    def finished(self) -> bool:
        return self.done == self.total

    def sentence(self) -> str:
        share = 100 * self.done / self.total if self.total else 100.0
        text = f"{self.done} of {plural(self.total, 'run')} finished ({share:.0f} %)"
        if not self.finished:
            text += (f"; {self.counts.get('pending', 0)} still pending — the study is running or "
                     "was stopped, and this report covers the finished runs only")
        return text + "."


def progress(df: pd.DataFrame) -> Progress:
    status = df["status"].astype(str) if "status" in df else pd.Series("pending", df.index)
    counts = {s: int((status == s).sum()) for s in STATUSES}
    counts.update({s: int(n) for s, n in status.value_counts().items() if s not in counts})
    return Progress(len(df), len(df) - counts["pending"], counts)


def finished_rows(df: pd.DataFrame) -> pd.DataFrame:
    """Rows of runs that have a result (pending rows have no metrics yet)."""
    return df if "status" not in df else df[df["status"].astype(str) != "pending"]


def failure_reasons(df: pd.DataFrame, factors: list[str]) -> pd.DataFrame:
    """One row per (status, reason) of unsuccessful runs: count and an example configuration."""
    columns = ["status", "reason", "runs", "example"]
    if "status" not in df:
        return pd.DataFrame(columns=columns)
    bad = df[~df["status"].astype(str).isin(["ok", "pending"])].copy()
    if bad.empty:
        return pd.DataFrame(columns=columns)
    errors = bad["error"] if "error" in bad else pd.Series("", bad.index)
    bad["reason"] = [(str(e).strip().splitlines() or [""])[-1] if isinstance(e, str) and e.strip()
                     else NO_REASON.get(s, "no reason recorded")
                     for e, s in zip(errors, bad["status"].astype(str))]
    bad["example"] = bad[factors].astype(str).agg(", ".join, axis=1) if factors else ""
    grouped = bad.groupby(["status", "reason"], sort=False)
    return pd.DataFrame({"runs": grouped.size(), "example": grouped["example"].first()}
                        ).reset_index()[columns]


# responses a detection or match cap bounds from above when it is reached
CAPPED = {"features_capped": ("SIFT detection cap (sfm.extraction.sift.max_num_features)",
                              "mean_features, total_keypoints, pct_matched"),
          "matches_capped": ("match cap per image pair (sfm.matching.max_num_matches)",
                             "num_matches, num_inlier_matches")}


def cap_notes(df: pd.DataFrame) -> list[str]:
    """One sentence per cap that some finished run reached in some of its images or pairs:
    how many runs, and the responses it bounds."""
    notes = []
    for column, (cap, responses) in CAPPED.items():
        if column not in df:
            continue
        shares = pd.to_numeric(df[column], errors="coerce")
        hit = int((shares > 0).sum())
        if hit:
            notes.append(f"In {hit} of {int(shares.notna().sum())} runs the {cap} was reached "
                         f"(in {100 * float(shares[shares > 0].mean()):.0f} % of their images "
                         f"or pairs, on average): {responses} are bounded by it there, so "
                         f"they measure the cap, not the images. Raise it in the study's "
                         f"`sfm:` section and run again.")
    return notes


def status_section(df: pd.DataFrame, factors: list[str], tables: dict) -> Section:
    state = progress(df)
    counts = pd.DataFrame({"status": list(state.counts), "runs": list(state.counts.values())})
    counts["share_pct"] = 100 * counts["runs"] / max(state.total, 1)
    reasons = failure_reasons(df, factors)
    tables["run_status"], tables["failures"] = counts, reasons
    section = Section("Run status", anchor="status")
    section.add(Paragraph(state.sentence(), "lead"),
                table(counts, "Runs by status.", rename={"share_pct": "share (%)"}))
    section.add(*[Paragraph(note, "note") for note in cap_notes(df)])
    if reasons.empty:
        section.add(Paragraph("No run failed."))
    else:
        section.add(table(reasons, "Why runs did not produce a model: the last line of each "
                                   "error, with one configuration it happened to."))
    return section
