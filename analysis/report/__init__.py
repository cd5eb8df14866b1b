"""`doe report`: the study's HTML and PDF report, its CSV tables and best.json.

    inputs     what a report is made of (a results table + the study's description)
    assemble   the Document: design, run status, one section per analysis, best, accuracy
    figures    matplotlib figures (greyscale-safe); style: their look and PNG encoding
    html, pdf  the two writers of the same Document; writer: atomic files on disk
"""

from .inputs import ReportInput, from_study
from .writer import FORMATS, PDF_PARTS, write_report

__all__ = ["FORMATS", "PDF_PARTS", "ReportInput", "from_study", "write_report"]
