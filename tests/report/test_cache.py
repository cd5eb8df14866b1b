"""A second report reuses the fits of the first: only an analysis whose definition or rows
changed is fitted again, and what is reused gives the same tables."""

from __future__ import annotations

import pandas as pd
import pytest

import analysis.report.analyses as analyses_module
from analysis.report import write_report
from analysis.report.cache import ResultCache, frame_digest
from doe.core.schema import AnalysisSpec

from .report_tables import make_input, results_table

ANALYSES = [AnalysisSpec(name="first", responses=["pct_matched", "mean_features"],
                         model="linear"),
            AnalysisSpec(name="second", where={"SET": ["s1"]}, factors=["EN", "PYR"],
                         responses=["pct_matched"], model="linear")]


@pytest.fixture
def fits(monkeypatch):
    """Counts the models fitted (one run_analysis per response of an analysis)."""
    calls = []
    real = analyses_module.run_analysis

    def counted(*args, **kwargs):
        calls.append(kwargs["responses"][0])
        return real(*args, **kwargs)
    monkeypatch.setattr(analyses_module, "run_analysis", counted)
    return calls


def _tables(folder) -> dict[str, pd.DataFrame]:
    return {p.stem: pd.read_csv(p) for p in sorted((folder / "tables").glob("*.csv"))}


def test_second_report_refits_only_the_edited_analysis(tmp_path, fits):
    cache = ResultCache(tmp_path / "cache")
    first = write_report(make_input(analyses=ANALYSES), tmp_path / "a", ("html",), jobs=1,
                         cache=cache)
    assert len(fits) == 3 and first.reused == 0
    fits.clear()
    same = write_report(make_input(analyses=ANALYSES), tmp_path / "b", ("html",), jobs=1,
                        cache=cache)
    assert fits == [] and same.reused == 4  # three fits and the best-configuration search
    edited = [ANALYSES[0], ANALYSES[1].model_copy(update={"alpha": 0.1})]
    again = write_report(make_input(analyses=edited), tmp_path / "c", ("html",), jobs=1,
                         cache=cache)
    assert fits == ["pct_matched"]  # the second analysis' one response
    assert again.reused == 2  # the first analysis' two responses (its selection changed)
    write_report(make_input(analyses=edited), tmp_path / "d", ("html",), jobs=1)
    for name, table in _tables(tmp_path / "d").items():
        pd.testing.assert_frame_equal(_tables(tmp_path / "c")[name], table, obj=name)


def test_a_changed_result_row_is_fitted_again(tmp_path, fits):
    cache = ResultCache(tmp_path / "cache")
    table = results_table()
    write_report(make_input(table, analyses=ANALYSES), tmp_path / "a", ("html",), jobs=1,
                 cache=cache)
    fits.clear()
    table.loc[table["SET"] == "s2", "pct_matched"] += 0.5  # runs the second analysis never reads
    write_report(make_input(table, analyses=ANALYSES), tmp_path / "b", ("html",), jobs=1,
                 cache=cache)
    assert sorted(fits) == ["mean_features", "pct_matched"]  # the first analysis only


def test_an_unreadable_entry_is_a_miss_not_an_error(tmp_path):
    cache = ResultCache(tmp_path)
    (tmp_path / "k.pickle").write_bytes(b"not a pickle")
    from analysis.report.cache import MISSING

    assert cache.get("k") is MISSING and cache.misses == 1
    cache.put("k", {"x": 1})
    assert cache.get("k") == {"x": 1} and cache.hits == 1


def test_prune_keeps_the_most_recently_used(tmp_path):
    import os

    cache = ResultCache(tmp_path)
    for i, key in enumerate(["old", "mid", "new"]):
        cache.put(key, b"x" * 1000)
        os.utime(tmp_path / f"{key}.pickle", (1000 + i, 1000 + i))
    cache.prune(max_bytes=2100)
    assert sorted(p.stem for p in tmp_path.glob("*.pickle")) == ["mid", "new"]


def test_frame_digest_sees_values_and_types():
    frame = pd.DataFrame({"a": [1, 2], "b": ["x", "y"]})
    assert frame_digest(frame) == frame_digest(frame.copy())
    assert frame_digest(frame) != frame_digest(frame.assign(a=[1, 3]))
    assert frame_digest(frame) != frame_digest(frame.astype({"a": float}))
