"""The PDF writer (analysis.report.pdf): page order, page counts, text as is, internal links.

The PDFs are read back with poppler (pdftotext, pdfinfo); links and the outline from the PDF's
own objects, which ReportLab writes uncompressed.
"""

from __future__ import annotations

import io
import re
import shutil
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from analysis.report import style  # noqa: E402
from analysis.report.document import Document, Figure, Paragraph, Section, Table  # noqa: E402
from analysis.report.pdf import write_pdf  # noqa: E402

EVIL = "<script>alert(1)</script> & a&b"
UNICODE = "η² = 0.41, ω² ≤ 0.38, уровень яркость"
HEADING = "Уровни & <levels>"  # a section title: escaped too
LONG = "a cell far too long for any column of a ten-column table " * 3

pytestmark = pytest.mark.skipif(
    shutil.which("pdftotext") is None or shutil.which("pdfinfo") is None,
    reason="poppler-utils is not installed (pdftotext, pdfinfo): the PDF cannot be read back")


def _png() -> bytes:
    fig, ax = plt.subplots(figsize=(5, 3))
    ax.plot([1, 3, 2])
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=style.DPI)
    plt.close(fig)
    return buffer.getvalue()


def _document() -> Document:
    summary = Section("Summary", anchor="summary").add(
        Paragraph("Best configuration: grey world.", "lead", link="analysis-1"),
        Paragraph(UNICODE))
    rows = [[f"level {i}", f"{i * 1.5:.2f}", "yes" if i % 7 == 0 else "no"] for i in range(60)]
    first = Section("Analysis 1: everything", anchor="analysis-1").add(
        Paragraph(EVIL, "note"),
        Table(["term", "p", "significant"], rows, caption="Terms of the model",
              marked=[i % 7 == 0 for i in range(60)], numeric=[False, True, False]))
    first.children.append(Section("Residuals", anchor="analysis-1-residuals").add(
        Figure(_png(), "Residuals against fitted values")))
    wide = Table([f"column {j}" for j in range(10)], [[LONG] * 10 for _ in range(3)],
                 caption="A table too wide for the page")
    second = Section("Analysis 2: grey only", anchor="analysis-2").add(wide)
    appendix = [Section("Run status", anchor="status").add(Paragraph("Every run finished."))]
    appendix[0].children.append(Section(HEADING).add(Paragraph("A heading's text is escaped.")))
    return Document("Demo study", "Which pre-processing works best", None, [first, second],
                    summary, appendix)


def _write(tmp_path, document: Document, part: str = "full"):
    path = tmp_path / f"{part}.pdf"
    counts = write_pdf(document, path, "2024-05-01 12:00", part=part)
    return path, counts


def _pages(path) -> list[str]:
    """pdftotext's text of each page (layout kept: lines in the order they stand)."""
    text = subprocess.run(["pdftotext", "-layout", str(path), "-"], capture_output=True,
                          text=True, check=True).stdout
    return text.split("\f")[:-1]  # the text ends with a form feed


def _pdfinfo(path) -> dict[str, str]:
    out = subprocess.run(["pdfinfo", str(path)], capture_output=True, text=True,
                         check=True).stdout
    return dict(line.split(":", 1) for line in out.splitlines() if ":" in line)


def _page_of(pages: list[str], first_line: str) -> int:
    """The 1-based page whose first line is `first_line`."""
    starts = [page.strip().splitlines()[0] if page.strip() else "" for page in pages]
    assert first_line in starts, starts
    return starts.index(first_line) + 1


def _link_targets(path) -> list[int]:
    """The page (1-based) each internal link annotation points to."""
    data = path.read_bytes()
    kids = re.search(rb"/Kids \[([^\]]*)\]", data).group(1)
    pages = [int(n) for n in re.findall(rb"(\d+) 0 R", kids)]
    targets = re.findall(rb"/Dest \[ (\d+) 0 R[^>]*/Subtype /Link", data)
    assert data.count(b"/Subtype /Link") == len(targets)  # every link is internal, understood
    return [pages.index(int(n)) + 1 for n in targets]


@pytest.fixture(scope="module")
def document() -> Document:
    return _document()


def test_page_one_holds_the_title_and_the_summary_the_body_and_appendix_follow(
        tmp_path, document):
    path, counts = _write(tmp_path, document)
    pages = _pages(path)
    assert pages[0].strip().splitlines()[0] == "Demo study"
    assert "Summary" in pages[0] and "Best configuration: grey world." in pages[0]
    assert "Written by sfm-doe (doe report) on 2024-05-01 12:00." in pages[0]
    assert "Analysis 1: everything" not in pages[0]
    contents = _page_of(pages, "Contents")
    body = _page_of(pages, "Analysis 1: everything")
    second = _page_of(pages, "Analysis 2: grey only")
    appendix = _page_of(pages, "Appendix")
    assert 1 < contents < body < second < appendix == len(pages)
    assert "Run status" in pages[-1]
    # the table spans two pages, its header repeated on the second
    assert "level 0" in pages[body - 1] and "level 59" in pages[second - 2]
    assert pages[second - 2].strip().splitlines()[0].split()[:2] == ["term", "p"]
    # the footer comes last on each page
    for number, page in enumerate(pages, start=1):
        assert page.strip().splitlines()[-1].strip() == f"Demo study — page {number}"


def test_counts_add_up_to_the_pages_and_the_summary_part_is_shorter(tmp_path, document):
    path, counts = _write(tmp_path, document)
    pages = _pages(path)
    assert counts["total"] == int(_pdfinfo(path)["Pages"]) == len(pages)
    assert counts["summary"] + counts["body"] + counts["appendix"] == counts["total"]
    assert counts["summary"] == _page_of(pages, "Analysis 1: everything") - 1
    assert counts["appendix"] == len(pages) - _page_of(pages, "Appendix") + 1
    assert counts["body"] >= 3  # two sections, the first one spanning two pages

    short, short_counts = _write(tmp_path, document, part="summary")
    assert short_counts == {"summary": short_counts["total"], "body": 0, "appendix": 0,
                            "total": int(_pdfinfo(short)["Pages"])}
    assert short_counts["total"] < counts["total"]
    text = "".join(_pages(short))
    assert "Best configuration: grey world." in text and "Analysis 1: everything" not in text


def test_a_summary_part_without_a_summary_lists_the_contents(tmp_path, document):
    bare = Document(document.title, document.subtitle, "Study not finished: 3 of 8 runs",
                    document.sections)
    path, counts = _write(tmp_path, bare, part="summary")
    pages = _pages(path)
    assert counts == {"summary": 1, "body": 0, "appendix": 0, "total": 1}
    assert "Study not finished: 3 of 8 runs" in pages[0]
    assert "Contents" in pages[0] and "Analysis 2: grey only" in pages[0]
    assert _link_targets(path) == []  # the sections are not in this PDF


def test_user_text_prints_as_it_is(tmp_path, document):
    path, _ = _write(tmp_path, document)
    text = "".join(_pages(path))
    assert f"Note: {EVIL}" in text
    assert UNICODE in text
    assert HEADING in text


def test_links_point_at_their_sections_and_none_dangles(tmp_path, document):
    path, _ = _write(tmp_path, document)
    pages = _pages(path)
    targets = _link_targets(path)
    body = _page_of(pages, "Analysis 1: everything")
    second = _page_of(pages, "Analysis 2: grey only")
    appendix = _page_of(pages, "Appendix")
    # the summary's "→ details" (page 1), then the contents' four entries
    assert targets == [body, body, second, appendix, appendix]
    assert "Best configuration: grey world. → details" in pages[0]
    outline = re.findall(rb"/Title \(([^)]*)\)", path.read_bytes())[1:8]  # [0]: the document's
    assert outline == [b"Summary", b"Contents", b"Analysis 1: everything", b"Residuals",
                       b"Analysis 2: grey only", b"Appendix", b"Run status"]

    short, _ = _write(tmp_path, document, part="summary")
    assert _link_targets(short) == []
    assert "→ details" not in _pages(short)[0]  # plain text where the section is absent


def test_a_table_too_wide_is_cut_to_the_page(tmp_path, document):
    path, _ = _write(tmp_path, document)
    page = _pages(path)[_page_of(_pages(path), "Analysis 2: grey only") - 1]
    rows = [line for line in page.splitlines() if line.startswith("a cell")]
    assert len(rows) == 3 and all(line.count("…") == 10 for line in rows)
    assert LONG.strip() not in page


def test_metadata_and_figure(tmp_path, document):
    path, _ = _write(tmp_path, document)
    info = _pdfinfo(path)
    assert info["Title"].strip() == "Demo study"
    assert info["Creator"].strip() == info["Author"].strip() == "sfm-doe"
    if shutil.which("pdfimages"):  # the figure's PNG, embedded at the size it was drawn
        listing = subprocess.run(["pdfimages", "-list", str(path)], capture_output=True,
                                 text=True, check=True).stdout.splitlines()[2:]
        image = next(line.split() for line in listing if line.split()[2] == "image")
        assert image[3:5] == ["550", "330"] and image[12:14] == [str(style.DPI)] * 2
    assert "Residuals against fitted values" in "".join(_pages(path))


def test_writes_to_a_file_object_and_refuses_an_unknown_part(document):
    buffer = io.BytesIO()
    counts = write_pdf(document, buffer, "now")
    assert buffer.getvalue().startswith(b"%PDF") and counts["total"] > 1
    with pytest.raises(ValueError, match="part"):
        write_pdf(document, io.BytesIO(), "now", part="appendix")
