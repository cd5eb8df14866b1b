"""Two-level effects, Lenth's PSE/ME/SME and the screening figures, against published numbers."""

import itertools

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402
from scipy import stats  # noqa: E402

from analysis.effects import half_normal_scores, lenth, screening, two_level_effects  # noqa: E402
from analysis.errors import AnalysisError  # noqa: E402

BM86_FACTORS = [f"X{i}" for i in range(1, 16)]

# Montgomery Example 6.2 (filtration rate, 2^4, one replicate), standard order (A fastest):
# (1), a, b, ab, c, ac, bc, abc, d, ad, bd, abd, cd, acd, bcd, abcd
FILTRATION_RATE = [45, 71, 48, 65, 68, 60, 80, 65, 43, 100, 45, 104, 75, 86, 70, 96]
# the effects quoted as Montgomery's (test_filtration_effects_and_pse cites them); the other ten are not checked here
FILTRATION_EFFECTS = {"A": 21.625, "A*C": -18.125, "A*D": 16.625, "D": 14.625, "C": 9.875}
FILTRATION_TERMS = ["A", "B", "C", "D", "A*B", "A*C", "A*D", "B*C", "B*D", "C*D", "A*B*C",
                    "A*B*D", "A*C*D", "B*C*D", "A*B*C*D"]


def filtration() -> pd.DataFrame:
    runs = [dict(zip("DCBA", levels)) for levels in itertools.product([-1, 1], repeat=4)]
    df = pd.DataFrame(runs)[list("ABCD")]
    df["rate"] = FILTRATION_RATE
    return df


@pytest.fixture
def bm86(ref) -> pd.DataFrame:
    return ref("bm86.csv")


@pytest.mark.parametrize("alpha, pse, me, sme", [
    (0.05, 0.2250000, 0.5783809, 1.1741965),
    (0.01, 0.2250000, 0.9072322, 1.6855749),
])
def test_bm86_y2_lenth_matches_bsmd_vignette(bm86, alpha, pse, me, sme):
    """cran/BsMD, inst/doc/BsMD.tex (commit 2d7712b989e413d59b81b84e6e2a4e42090d5b51):
    `LenthPlot(shrinkage.lm)` and `LenthPlot(shrinkage.lm, alpha = 0.01, adj = 0.2)`, the model
    `lm(y2 ~ X1+...+X15)` of vignettes/BsMD.Rnw (commit b643429fc04f2c4755de4de184963d91dd06f172),
    print alpha, PSE, ME, SME = 0.0500000 0.2250000 0.5783809 1.1741965 and
    0.0100000 0.2250000 0.9072322 1.6855749."""
    result = screening(bm86, "y2", BM86_FACTORS, alpha=alpha, max_order=1)
    assert len(result.effects) == 15 and result.lenth.m == 15
    assert result.lenth.alpha == alpha
    assert result.lenth.df == pytest.approx(5.0)
    assert result.lenth.pse == pytest.approx(pse, rel=1e-6)
    assert result.lenth.me == pytest.approx(me, rel=1e-6)
    assert result.lenth.sme == pytest.approx(sme, rel=1e-6)
    # the vignette's plot shows X14 and X15 beyond SME, nothing else beyond ME
    assert set(result.effects.loc[result.effects["active_sme"], "term"]) == {"X14", "X15"}
    assert result.active == ["X15", "X14"]


def test_bm86_y4_lenth_matches_bsmd_vignette(bm86):
    """cran/BsMD, inst/doc/BsMD.tex (commit 2d7712b989e413d59b81b84e6e2a4e42090d5b51):
    `LenthPlot(yield.lm, alpha = 0.05, ...)`, `lm(y4 ~ X1+...+X15)`, prints
    0.0500000 0.1143750 0.2940103 0.5968832."""
    result = lenth(two_level_effects(bm86, "y4", BM86_FACTORS, max_order=1)["effect"])
    assert result.pse == pytest.approx(0.1143750, rel=1e-6)
    assert result.me == pytest.approx(0.2940103, rel=1e-6)
    assert result.sme == pytest.approx(0.5968832, rel=1e-6)


def test_bm86_default_order_is_the_15_main_effects(bm86):
    """cran/BsMD, inst/doc/BsMD.tex: BM86.data is a saturated 16-run design, so every
    interaction is aliased with one of X1..X15 and the 15 effects are the main effects; y2's
    PSE is the printed 0.2250000."""
    result = screening(bm86, "y2", BM86_FACTORS)
    assert result.effects["term"].tolist() == BM86_FACTORS
    assert result.lenth.pse == pytest.approx(0.2250000, rel=1e-6)


def test_filtration_effects_and_pse():
    """D. C. Montgomery, Design and Analysis of Experiments, Example 6.2 (filtration rate, 2^4,
    one replicate). Data as typed in the BsMD2 `Lenth` Rd example
    (rdrr.io/github/ana-vela7/BsMD2/man/Lenth.html, "#Example 6.2 Douglas C. Montgomery") and the
    jasp-stats test comment "Montgomery, Design and Analysis of Experiments, Table 6.10"; effects
    as quoted from Montgomery: A 21.625, AC -18.125, AD 16.625, D 14.625, C 9.875. Lenth values
    of section 6.5 (secondary quotes of the textbook): PSE = 2.625, ME = 6.75, SME = 13.70, with
    A, C, D, AC and AD active."""
    result = screening(filtration(), "rate", list("ABCD"))
    table = result.effects.set_index("term")
    assert list(table.index) == FILTRATION_TERMS
    for term, effect in FILTRATION_EFFECTS.items():
        assert table.loc[term, "effect"] == pytest.approx(effect, abs=1e-4)
    assert (table["aliases"] == "").all() and result.effects.attrs["defining_relation"] == []
    assert result.lenth.pse == pytest.approx(2.625)
    assert result.lenth.me == pytest.approx(6.75, abs=5e-3)
    assert result.lenth.sme == pytest.approx(13.70, abs=5e-3)
    assert set(result.active) == {"A", "C", "D", "A*C", "A*D"}
    assert table.loc["A", "t_pse"] == pytest.approx(21.625 / 2.625)


def test_half_fraction_reports_aliases_once():
    """The 2^(4-1) half of Montgomery's filtration design (Example 6.2 data, cited in test_filtration_effects_and_pse)
    with generator D = ABC: 8 runs estimate 7 effects, each aliased with one other term, and
    ABCD is the defining relation."""
    df = filtration()
    half = df[df["A"] * df["B"] * df["C"] == df["D"]]
    table = two_level_effects(half, "rate", list("ABCD"))
    assert len(table) == 7
    assert table["term"].tolist() == ["A", "B", "C", "D", "A*B", "A*C", "A*D"]
    aliases = dict(zip(table["term"], table["aliases"]))
    assert aliases["D"] == "A*B*C" and aliases["A"] == "B*C*D" and aliases["A*B"] == "C*D"
    assert table.attrs["defining_relation"] == ["A*B*C*D"]
    other = df[-df["A"] * df["B"] * df["C"] == df["D"]]  # D = -ABC: negated aliases
    table = two_level_effects(other, "rate", list("ABCD"))
    assert dict(zip(table["term"], table["aliases"]))["D"] == "-A*B*C"


def test_levels_order_and_text_labels():
    """Sorted labels give − then +; `levels` reverses it, and with it the sign of the effect.
    (Montgomery Example 6.2 data: A = 21.625.)"""
    df = filtration()
    df["A"] = df["A"].map({-1: "low", 1: "high"})
    flipped = two_level_effects(df, "rate", list("ABCD"), max_order=1)  # 'high' < 'low'
    assert flipped.set_index("term").loc["A", "effect"] == pytest.approx(-21.625)
    given = two_level_effects(df, "rate", list("ABCD"), max_order=1,
                              levels={"A": ["low", "high"]})
    assert given.set_index("term").loc["A", "effect"] == pytest.approx(21.625)


def test_half_normal_scores():
    scores = half_normal_scores(5)
    i = np.arange(1, 6)
    np.testing.assert_allclose(scores, stats.norm.ppf(0.5 + 0.5 * (i - 0.5) / 5), rtol=1e-12)
    assert np.all(np.diff(scores) > 0) and scores[0] > 0


def test_three_level_factor_is_an_error():
    df = pd.DataFrame({"A": [1, 2, 3, 1, 2, 3], "B": [0, 0, 0, 1, 1, 1],
                       "y": [1.0, 2.0, 3.0, 4.0, 5.0, 6.5]})
    with pytest.raises(AnalysisError, match="factor 'A' has 3 level"):
        two_level_effects(df, "y", ["A", "B"])


def test_non_regular_designs_are_errors():
    df = filtration().iloc[:-1]  # one run missing: unbalanced
    with pytest.raises(AnalysisError, match="not a regular two-level design"):
        two_level_effects(df, "rate", list("ABCD"))
    # 12-run Plackett-Burman: main effects orthogonal, interactions partially aliased
    row = [1, 1, -1, 1, 1, 1, -1, -1, -1, 1, -1]
    runs = [row[-s:] + row[:-s] for s in range(11)] + [[-1] * 11]
    pb = pd.DataFrame(np.array(runs)[:, :5], columns=list("ABCDE"))
    pb["y"] = np.arange(12.0)
    with pytest.raises(AnalysisError, match="neither orthogonal nor aliased"):
        two_level_effects(pb, "y", list("ABCDE"))
    assert len(two_level_effects(pb, "y", list("ABCDE"), max_order=1)) == 5


def test_lenth_zero_pse_is_an_error():
    with pytest.raises(AnalysisError, match="PSE is 0"):
        lenth([0.0, 0.0, 0.0, 1.0])


def test_figures_have_one_bar_and_one_point_per_effect(bm86):
    from matplotlib import pyplot as plt

    from analysis.report.effects_figures import half_normal_plot, pareto_chart

    result = screening(bm86, "y2", BM86_FACTORS, max_order=1)
    fig = pareto_chart(result, "BM86 y2")
    ax = fig.axes[0]
    assert len(ax.containers) == 1 and len(ax.containers[0].patches) == 15
    widths = [p.get_width() for p in ax.containers[0].patches]
    assert widths == sorted(widths) and widths[-1] == pytest.approx(3.1)
    assert ax.get_legend() is not None and len(ax.get_legend().get_texts()) == 2
    assert ax.get_title() == "BM86 y2"
    plt.close(fig)

    fig = half_normal_plot(result, "BM86 y2")
    ax = fig.axes[0]
    points, line = ax.lines[0], ax.lines[1]
    assert len(points.get_xdata()) == 15
    np.testing.assert_allclose(points.get_xdata(), half_normal_scores(15))
    x, y = line.get_data()
    assert x[0] == 0 and y[0] == 0 and y[1] / x[1] == pytest.approx(result.lenth.pse)
    assert {t.get_text() for t in ax.texts} >= {"X14", "X15"}
    plt.close(fig)


def test_doe_anova_on_an_unreplicated_two_level_table_prints_lenth(capsys, tmp_path):
    """`doe anova` with the saturated model leaves no error df: it prints the effects with
    Lenth's PSE and margins of error (Montgomery Example 6.2, as above), text and JSON."""
    import json

    from doe.cli import main

    path = tmp_path / "filtration.csv"
    filtration().to_csv(path, index=False)
    args = ["anova", str(path), "--response", "rate", "--factors", *"ABCD", "--model", "full"]
    assert main(args + ["--json"]) == 0
    doc = json.loads(capsys.readouterr().out)["screening"]
    assert doc["pse"] == pytest.approx(2.625) and doc["me"] == pytest.approx(6.75, abs=5e-3)
    effects = {row["term"]: row["effect"] for row in doc["effects"]}
    assert effects["A"] == pytest.approx(21.625) and effects["A*C"] == pytest.approx(-18.125)
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "Lenth 1989: PSE 2.625" in out and "A*C" in out


def test_the_report_draws_pareto_and_half_normal_for_a_saturated_two_level_fit():
    """An analysis of the filtration 2^4 with the full model leaves no error df: its report
    section gets the Pareto chart and the half-normal plot (real PNGs); with a main-effects
    model (error df left) it gets neither."""
    from analysis.report.model_figures import screening_blocks
    from analysis.study import run_analysis

    df = filtration()
    for model, expected in (("full", ["Pareto chart of rate", "half-normal plot of rate"]),
                            ("linear", [])):
        result = run_analysis(df, factors=list("ABCD"), responses=["rate"], model=model)
        blocks = screening_blocks(df, result.results["rate"], None)
        assert [b.alt for b in blocks] == expected
        assert all(b.png.startswith(b"\x89PNG") for b in blocks)


# Montgomery & Runger Example 14-4, Table 14-18 (data/SOURCES.md): effect, T
ROUGHNESS = {"feed": (3.375, 4.32), "depth": (1.625, 2.08), "angle": (0.875, 1.12),
             "feed*depth": (1.375, 1.76), "feed*angle": (0.125, 0.16),
             "depth*angle": (-0.625, -0.80), "feed*depth*angle": (1.125, 1.44)}


def test_replicated_effects_standardised_as_minitab_prints(ref):
    from analysis.effects import standardized_effects

    result = standardized_effects(ref("roughness.csv"), "roughness", ["feed", "depth", "angle"])
    assert result.df == 8 and result.mse == pytest.approx(2.4375)
    assert result.se / 2 == pytest.approx(0.3903, abs=5e-5)  # Minitab's "StDev Coef"
    table = result.effects.set_index("term")
    for term, (effect, t) in ROUGHNESS.items():
        assert table.at[term, "effect"] == pytest.approx(effect)
        assert table.at[term, "t"] == pytest.approx(t, abs=0.005)
    assert table.at["feed", "p"] == pytest.approx(0.003, abs=5e-4)
    assert table.at["depth", "p"] == pytest.approx(0.071, abs=5e-4)
    assert table.index[table["active"]].tolist() == ["feed"]  # |t| > t(0.975, 8) = 2.306


def test_unreplicated_or_unequally_replicated_runs_cannot_be_standardised(ref):
    from analysis.effects import standardized_effects

    once = ref("roughness.csv").iloc[::2]
    with pytest.raises(AnalysisError, match="no replicated runs"):
        standardized_effects(once, "roughness", ["feed", "depth", "angle"])
    uneven = pd.concat([ref("roughness.csv"), ref("roughness.csv").iloc[:2]])
    with pytest.raises(AnalysisError, match="not balanced"):
        standardized_effects(uneven, "roughness", ["feed", "depth", "angle"])


def test_the_report_standardises_a_replicated_two_level_fit(ref):
    from analysis.report.effects_figures import judged
    from analysis.report.model_figures import screening_blocks
    from analysis.study import run_analysis

    df = ref("roughness.csv")
    result = run_analysis(df, factors=["feed", "depth", "angle"], responses=["roughness"],
                          model="full")
    blocks = screening_blocks(df, result.results["roughness"], None)
    assert [b.alt for b in blocks] == ["Pareto chart of roughness",
                                       "half-normal plot of roughness"]
    assert "MSE 2.438 on 8 df" in blocks[0].caption and "t = 2.306" in blocks[0].caption
    from analysis.effects import standardized_effects

    chart = judged(standardized_effects(df, "roughness", ["feed", "depth", "angle"]))
    assert chart.table["value"].max() == pytest.approx(4.32, abs=0.005)
    assert chart.slope == pytest.approx(2 * 0.3903, abs=1e-4)
