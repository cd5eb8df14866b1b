"""Comparison intervals of any model (analysis.intervals): from the fit's own adjusted pairwise
comparisons, intervals that separate exactly the significant pairs when the pairs' standard
errors are equal (a balanced mixed model), anovan's half-widths reproduced, and none where a
model's comparisons give no interval per level."""

import itertools

import numpy as np
import pytest

from analysis.anova import anova
from analysis.glm import fit_binomial
from analysis.intervals import comparison_intervals
from analysis.mixed import fit_mixed
from analysis.multcompare import multcompare

from .conftest import read


def _overlaps(intervals) -> dict[tuple[str, str], bool]:
    rows = intervals.set_index("group")
    low, high = rows["low"], rows["high"]
    return {(a, b): low[a] <= high[b] and low[b] <= high[a]
            for a, b in itertools.combinations(rows.index, 2)}


@pytest.fixture(scope="module")
def ham_fit():
    return fit_mixed(read("ham.csv"), "Informed.liking", ["Product"], random="Consumer")


def test_balanced_mixed_intervals_overlap_exactly_when_not_significant(ham_fit):
    compared = ham_fit.compare("Product", ctype="tukey-kramer")
    intervals = comparison_intervals(ham_fit.means("Product"), compared.comparisons,
                                     ham_fit.comparison_scale)
    overlap = _overlaps(intervals)
    significant = {(r.group1, r.group2): bool(r.significant)
                   for r in compared.comparisons.itertuples()}
    assert any(significant.values()) and not all(significant.values())
    assert all(overlap[pair] == (not significant[pair]) for pair in significant)
    means = ham_fit.means("Product")["mean"].to_numpy()
    assert np.all(intervals["low"] < means) and np.all(means < intervals["high"])


def test_anovans_own_halfwidths_are_reproduced(battery):
    fit = anova(battery, "life", ["material", "temperature"], model="full")
    result = multcompare(fit, "material")
    intervals = comparison_intervals(result.means, result.comparisons, "difference")
    assert (intervals["high"] - intervals["mean"]).to_numpy() == pytest.approx(
        result.means["halfwidth"].to_numpy())


def test_binomial_intervals_are_on_the_logit_scale_shown_as_probabilities():
    esoph = read("esoph.csv").assign(n=lambda d: d["ncases"] + d["ncontrols"])
    levels = {"agegp": ["25-34", "35-44", "45-54", "55-64", "65-74", "75+"],
              "alcgp": ["0-39g/day", "40-79", "80-119", "120+"]}
    fit = fit_binomial(esoph, "ncases", "n", list(levels), model="linear", family="binomial",
                       levels=levels)
    compared = fit.compare("alcgp", ctype="tukey-kramer")
    means = fit.means("alcgp")
    intervals = comparison_intervals(means, compared.comparisons, fit.comparison_scale)
    assert np.all((0 < intervals["low"]) & (intervals["high"] < 1))
    logit = lambda p: np.log(p / (1 - p))  # noqa: E731
    width = (logit(intervals["high"]) - logit(intervals["low"])).to_numpy() / 2
    assert logit(intervals["high"]).to_numpy() - width == pytest.approx(
        logit(means["mean"]).to_numpy())
    # two levels' half-widths add up to about their pair's critical log odds ratio
    first = compared.comparisons.iloc[0]
    bound = (np.log(first["upper"]) - np.log(first["lower"])) / 2
    assert width[0] + width[1] == pytest.approx(bound, rel=0.2)


def test_comparisons_with_a_control_give_no_interval_per_level(ham_fit):
    compared = ham_fit.compare("Product", ctype="dunnett", control="1")
    assert comparison_intervals(ham_fit.means("Product"), compared.comparisons,
                                ham_fit.comparison_scale) is None


def test_rank_comparisons_give_none(ham_fit):
    compared = ham_fit.compare("Product", ctype="tukey-kramer")
    assert comparison_intervals(ham_fit.means("Product"), compared.comparisons, "rank") is None
