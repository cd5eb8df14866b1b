"""The real `doe run` + `doe report` on a small study of real underwater frames (or, where
../shared is absent, of generated ones), then the page in headless Chromium and the PDF through
poppler.

The study's image set is named `<script>alert(1)</script>`: the screenshot must show the text
and the page source must hold it escaped. Chromium runs once for the whole module.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from doe.cli import main

EVIL = "<script>alert(1)</script>"
BROWSER = shutil.which("chromium") or shutil.which("chromium-browser")
STUDY = f"""\
name: e2e
output: out
sets:
  "{EVIL}": {{path: images}}
factors:
  EN: [OR, GW]
  PYR: [{{pyramid}}]
  CH: [RGB, G]
  SET: ["{EVIL}"]
analyses:
  - {{name: everything, model: linear}}
  - {{name: grey only, where: {{CH: G}}, factors: [EN, PYR], responses: [mean_features]}}
"""


@pytest.fixture(scope="module")
def study_report(tmp_path_factory, request):
    """Run the 8-run study with the real CLI and write its report; returns the report folder."""
    root = tmp_path_factory.mktemp("e2e")
    frames = Path(request.config.rootpath) / ".." / "shared" / "data" / "subvo-pool" / "images"
    pyramid = "3, 4"  # the pool frames are 1280×720 and richly textured
    if not frames.is_dir():  # a user's clone has no ../shared: the product's own scenes instead
        from scenes import generate_set

        frames = generate_set(root / "generated", preset="aerial_clean", images=4,
                              size="1280x720", seed=1) / "images"
        pyramid = "1, 2"
    (root / "images").mkdir()
    for image in sorted(frames.iterdir())[:4]:
        shutil.copy(image, root / "images" / image.name)
    (root / "study.yaml").write_text(STUDY.replace("{pyramid}", pyramid))
    ran = subprocess.run([sys.executable, "-m", "doe.cli", "run", str(root / "study.yaml")],
                         capture_output=True, text=True, timeout=300)
    assert ran.returncode == 0, ran.stderr
    assert main(["report", str(root / "study.yaml")]) == 0
    return root / "out" / "report"


@pytest.fixture(scope="module")
def screenshot(study_report):
    if BROWSER is None:
        pytest.skip("chromium is not installed (apt-get install chromium)")
    target = study_report.parent / "screenshot.png"
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run([BROWSER, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                        "--no-first-run", "--disable-background-networking",
                        "--disable-component-update", "--disable-sync",
                        f"--user-data-dir={profile}", f"--screenshot={target}",
                        "--window-size=1280,2000", (study_report / "report.html").as_uri()],
                       capture_output=True, timeout=120)
    assert target.is_file(), "chromium wrote no screenshot"
    return target


def test_report_folder_is_complete(study_report):
    names = {p.name for p in study_report.iterdir()}
    assert names == {"report.html", "report.pdf", "tables", "best.json"}
    tables = {p.name for p in (study_report / "tables").iterdir()}
    assert {"01_everything_anova.csv", "02_grey-only_means.csv", "ranking.csv"} <= tables


def test_page_source_escapes_the_set_name(study_report):
    page = (study_report / "report.html").read_text()
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page and EVIL not in page


def test_screenshot_is_not_blank(screenshot):
    import matplotlib.image as mpimg

    pixels = mpimg.imread(screenshot)[..., :3]
    assert pixels.shape[:2] == (2000, 1280)
    dark = (pixels.mean(axis=2) < 0.5).mean()
    assert 0.005 < dark < 0.5 and np.std(pixels) > 0.05  # text and figures, not a blank page


def test_a_second_report_reuses_every_fit_and_prints_its_pages(study_report, tmp_path, capsys):
    capsys.readouterr()
    study = study_report.parent.parent / "study.yaml"
    assert main(["report", str(study), "--out", str(tmp_path / "again"), "--pdf",
                 "summary"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"pdf +\S+report\.pdf +\((\d+) pages: summary \1\)", out), out
    reused, computed = map(int, re.search(r"fits +(\d+) reused from earlier reports, (\d+) "
                                          r"computed", out).groups())
    assert reused >= 3 and computed == 0


def test_pdf_renders_with_one_section_per_analysis(study_report, tmp_path):
    if not (shutil.which("pdftoppm") and shutil.which("pdftotext")):
        pytest.skip("poppler-utils is not installed (pdftoppm, pdftotext)")
    pdf = study_report / "report.pdf"
    subprocess.run(["pdftoppm", "-r", "30", "-png", str(pdf), str(tmp_path / "page")],
                   check=True, timeout=120)
    assert len(list(tmp_path.glob("page-*.png"))) >= 4
    text = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], capture_output=True,
                          text=True, check=True).stdout
    pages = text.split("\f")
    starts = [p.strip().splitlines()[0] for p in pages if p.strip()]
    assert "Analysis 1: everything" in starts and "Analysis 2: grey only" in starts
    assert EVIL in text  # the PDF prints the name as it is
