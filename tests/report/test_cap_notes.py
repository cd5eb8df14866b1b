"""The report says when a detection or match cap bounded the runs' responses."""

from __future__ import annotations

import math

import pandas as pd

from analysis.report.status import cap_notes


def test_a_reached_cap_is_one_note_naming_the_runs_and_the_responses():
    table = pd.DataFrame({"features_capped": [0.0, 0.5, 1.0, math.nan],
                          "matches_capped": [0.0, 0.0, 0.0, math.nan]})
    notes = cap_notes(table)
    assert len(notes) == 1
    assert notes[0].startswith("In 2 of 3 runs the SIFT detection cap")
    assert "(in 75 % of their images" in notes[0] and "mean_features" in notes[0]
    assert "max_num_features" in notes[0]


def test_no_note_where_no_cap_was_reached_or_nothing_was_measured():
    assert cap_notes(pd.DataFrame({"features_capped": [0.0, 0.0]})) == []
    assert cap_notes(pd.DataFrame({"status": ["ok"]})) == []  # results from before the column
