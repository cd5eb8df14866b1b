"""The reference study's report (studies/baiae.yaml: 273 runs, 12 analyses) from a generated
results table: its PDF opens with the answer, and the HTML summary renders in Chromium.

The screenshot is kept in `build/test-artifacts/` (or `$DOE_TEST_ARTIFACTS`) for a person to
look at.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

from analysis.report import write_report

from .study_results import study_input

REPO = Path(__file__).resolve().parents[2]
BROWSER = shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("baiae") / "report"
    written = write_report(study_input(REPO / "studies" / "baiae.yaml"), out)
    return written


def _text(pdf: Path, *pages: str) -> str:
    return subprocess.run(["pdftotext", "-layout", *pages, str(pdf), "-"], capture_output=True,
                          text=True, check=True).stdout


def test_pdf_opens_with_the_chosen_configuration_and_the_ranked_factors(reference):
    if not shutil.which("pdftotext"):
        pytest.skip("poppler-utils is not installed (pdftotext)")
    best = json.loads(reference["best"].read_text())["configuration"]
    first = " ".join(_text(reference["pdf"], "-f", "1", "-l", "1").split())
    chosen = ", ".join(f"{f} = {lv}" for f, lv in best.items())
    assert f"Recommended: {chosen}." in first
    assert "Factors ranked by influence per response, analysis 'main'" in first
    # the main analysis' responses each with their factors in order of influence
    for response in ("pct_oriented", "pct_matched", "mean_features"):
        assert response in first
    assert reference.pages["summary"] <= 2


def test_page_count_adds_up_and_the_appendix_comes_last(reference):
    if not shutil.which("pdfinfo"):
        pytest.skip("poppler-utils is not installed (pdfinfo)")
    info = subprocess.run(["pdfinfo", str(reference["pdf"])], capture_output=True, text=True,
                          check=True).stdout
    pages = int(next(line.split()[-1] for line in info.splitlines() if line.startswith("Pages")))
    counts = reference.pages
    assert pages == counts["total"] == counts["summary"] + counts["body"] + counts["appendix"]
    last = _text(reference["pdf"], "-f", str(pages - counts["appendix"] + 1), "-l",
                 str(pages - counts["appendix"] + 1))
    assert "Appendix" in last and "Analysis 2: set-s1" in last


def test_html_summary_renders_in_chromium(reference):
    if BROWSER is None:
        pytest.skip("chromium is not installed (apt-get install chromium)")
    artifacts = Path(os.environ.get("DOE_TEST_ARTIFACTS", REPO / "build" / "test-artifacts"))
    artifacts.mkdir(parents=True, exist_ok=True)
    target = artifacts / "reference-summary.png"
    target.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                        "--no-first-run", "--disable-background-networking",
                        "--disable-component-update", "--disable-sync",
                        f"--user-data-dir={profile}", f"--screenshot={target}",
                        "--window-size=1280,1400", reference["html"].as_uri()],
                       capture_output=True, timeout=180)
    assert target.is_file(), "chromium wrote no screenshot"
    import matplotlib.image as mpimg

    pixels = mpimg.imread(target)[..., :3]
    # the summary's box (a 2 px black frame) spans the page's width near its top
    dark_rows = (pixels.mean(axis=2) < 0.2).mean(axis=1)
    assert (dark_rows[:400] > 0.6).any(), "no summary frame near the top of the page"
    page = reference["html"].read_text()
    assert page.index('id="summary"') < page.index("<nav")


def test_a_link_into_the_appendix_opens_its_folded_section(reference):
    """The appendix is folded without any script: the browser opens the <details> that holds
    the section a link points to (here the contents' link to analysis 3, set s2)."""
    if BROWSER is None:
        pytest.skip("chromium is not installed (apt-get install chromium)")
    with tempfile.TemporaryDirectory() as profile:
        dom = subprocess.run([BROWSER, "--headless", "--no-sandbox", "--disable-gpu",
                              f"--user-data-dir={profile}", "--dump-dom",
                              reference["html"].as_uri() + "#analysis-3"],
                             capture_output=True, text=True, timeout=180).stdout
    folds = dom.split("<details")[1:]
    opened = [fold for fold in folds if fold.startswith(' open=""')]
    assert len(folds) == 7 and len(opened) == 1
    assert "Analysis 3: set-s2" in opened[0].split("</summary>")[0]
