"""`doe report`: the study's HTML and PDF report, its CSV tables and best.json.

    inputs     what a report is made of (a results table + the study's description)
    assemble   the Document: summary; design, run status, one section per analysis, best,
               accuracy; the appendix (analyses of one image set)
    summary    the answer first, read from the finished sections
    cache      fits reused between reports (the user's cache folder)
    figures    matplotlib figures (greyscale-safe); style: their look and PNG encoding
    html, pdf  the two writers of the same Document (pdf_blocks: the PDF's flowables);
               writer: atomic files on disk
"""

from .inputs import ReportInput, from_study
from .writer import FORMATS, PDF_PARTS, write_report

__all__ = ["FORMATS", "PDF_PARTS", "ReportInput", "from_study", "write_report"]
