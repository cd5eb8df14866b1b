"""The PDF writer: the report's Document set on A4 pages with ReportLab's platypus.

Why ReportLab: text is set as text (selectable, searchable, in embedded DejaVu fonts, so any
Unicode a study uses prints as it is), the figures' PNGs are embedded pixel for pixel (never
resampled), sections become link destinations and outline (bookmark) entries, and pages flow —
a table may span pages with its header repeated — without a drawing per page. Everything
platypus does (line and page breaking, repeated headers, links, the outline) is left to it;
the few things done here by hand are marked so (a table's font size, cutting cells too wide).

Page 1 holds the title block and the summary (the answer a reader wants first); then the
contents, then the body — each top-level section on a new page — and last the appendix.
"""

from __future__ import annotations

import io
from contextlib import contextmanager
from functools import cache
from pathlib import Path
from xml.sax.saxutils import escape

import matplotlib
from reportlab import rl_config
from reportlab.lib import colors
from reportlab.lib.pagesizes import A4
from reportlab.lib.styles import ParagraphStyle
from reportlab.lib.units import inch
from reportlab.lib.utils import ImageReader
from reportlab.pdfbase import pdfmetrics
from reportlab.pdfbase.ttfonts import TTFont
from reportlab.platypus import (BaseDocTemplate, CondPageBreak, Flowable, Frame, Image,
                                KeepTogether, PageBreak, PageTemplate, Paragraph, Spacer,
                                Table, TableStyle)

from . import document as doc
from . import style

PAGE_W, PAGE_H = A4
MARGIN = 0.6 * inch
TEXT_W, TEXT_H = PAGE_W - 2 * MARGIN, PAGE_H - 2 * MARGIN

SANS, BOLD, ITALIC, MONO, MONO_BOLD = ("DejaVuSans", "DejaVuSans-Bold", "DejaVuSans-Oblique",
                                       "DejaVuSansMono", "DejaVuSansMono-Bold")
LINK_COLOUR = "#1f5fbf"
TABLE_SIZES = (8.0, 5.5)  # a table's font size, largest and smallest, in points
CELL_PAD = 0.35           # a cell's left and right padding, in ems
ROWS_KEPT = 3             # a table's first rows, kept with its caption and header
MARKED_BACKGROUND = colors.HexColor("#eeeeee")


@cache
def _register_fonts() -> None:
    """matplotlib's bundled DejaVu fonts: a declared dependency, and they cover Greek, Cyrillic
    and the maths signs the report prints (η², ω², ≤)."""
    folder = Path(matplotlib.get_data_path()) / "fonts" / "ttf"
    for name in (SANS, BOLD, ITALIC, MONO, MONO_BOLD):  # mono: none of today's blocks uses it
        pdfmetrics.registerFont(TTFont(name, str(folder / f"{name}.ttf")))
    # <b> and <i> in a Paragraph pick the family's faces
    pdfmetrics.registerFontFamily(SANS, normal=SANS, bold=BOLD, italic=ITALIC, boldItalic=BOLD)
    pdfmetrics.registerFontFamily(MONO, normal=MONO, bold=MONO_BOLD, italic=MONO,
                                  boldItalic=MONO_BOLD)


def _style(name: str, size: float, font: str = SANS, **kwargs) -> ParagraphStyle:
    return ParagraphStyle(name, fontName=font, fontSize=size, leading=size * 1.25, **kwargs)


STYLES = {
    "title": _style("title", 22, BOLD, spaceAfter=6),
    "subtitle": _style("subtitle", 11, spaceAfter=6),
    "banner": _style("banner", 10, BOLD, spaceAfter=4),
    "written": _style("written", 8, ITALIC, spaceAfter=14),
    "part": _style("part", 20, BOLD, spaceAfter=10),  # "Contents", "Appendix"
    "text": _style("text", 9, spaceAfter=4),
    "lead": _style("lead", 9, BOLD, spaceAfter=4),
    "note": _style("note", 9, spaceAfter=4),
    "caption": _style("caption", 8, ITALIC, spaceAfter=2),
    "figure caption": _style("figure caption", 8, ITALIC, spaceBefore=2, spaceAfter=8),
    "contents": _style("contents", 10, leftIndent=12, spaceAfter=2),
    "contents child": _style("contents child", 9, leftIndent=28, spaceAfter=1),
}
HEADINGS = {  # by depth: a top-level section, its children, theirs and deeper
    1: _style("h1", 16, BOLD, spaceAfter=6),
    2: _style("h2", 12, BOLD, spaceBefore=8, spaceAfter=4),
    3: _style("h3", 10, BOLD, spaceBefore=6, spaceAfter=3),
}


# --- the flowables of our own: a heading that is a destination, a mark that notes a page --------

class Heading(Paragraph):
    """A section heading: the link destination `key` and an outline entry at `level`."""

    def __init__(self, title: str, style_: ParagraphStyle, key: str, level: int):
        super().__init__(escape(title), style_)
        self.title, self.key, self.level = title, key, level

    def split(self, width, height):
        return []  # a heading moves whole to the next page, never half of it

    def draw(self):
        self.canv.bookmarkHorizontal(self.key, 0, self.height)
        self.canv.addOutlineEntry(self.title, self.key, self.level)
        super().draw()


class PageMark(Flowable):
    """Draws nothing; notes in `pages` the page it lands on (where a part starts)."""

    def __init__(self, part: str, pages: dict[str, int]):
        super().__init__()
        self.part, self.pages = part, pages

    def wrap(self, width, height):
        return 0, 0

    def draw(self):
        self.pages[self.part] = self.canv.getPageNumber()


# --- what one write needs to know: the destinations it writes ----------------------------------

class Keys:
    """Destination names: a section's anchor, or a made-up name where it has none (or repeats
    one). `written` holds the names of what this PDF writes: the only ones a link may name
    (ReportLab fails on a link to a destination it never saw)."""

    def __init__(self):
        self.written: set[str] = set()
        self._of: dict[int, str] = {}  # by id(section): the sections outlive the write

    def add(self, sections: list[doc.Section]) -> None:
        for section in sections:
            self._of[id(section)] = self.unique(section.anchor)
            self.add(section.children)

    def unique(self, anchor: str) -> str:
        key, n = anchor, len(self.written)
        while not key or key in self.written:
            n += 1
            key = f"section-{n}"
        self.written.add(key)
        return key

    def of(self, section: doc.Section) -> str:
        return self._of.get(id(section), "")

    def link(self, key: str, text: str) -> str:
        """Paragraph markup: `text` linked to `key`, or plain where this PDF lacks it."""
        if key not in self.written:
            return escape(text)
        href = escape(key, {'"': "&quot;"})
        return f'<a href="#{href}" color="{LINK_COLOUR}">{escape(text)}</a>'

    def details(self, anchor: str) -> str:
        """" → details" linked to `anchor`; "" for no anchor, or one this PDF lacks."""
        return " " + self.link(anchor, "→ details") if anchor in self.written else ""


# --- blocks: each gives its flowables and the height of its start -------------------------------
# (the start is what a heading above it keeps with, so no heading stands alone at a page foot)

def _keep(height: float) -> CondPageBreak:
    """A page break unless `height` is left on the page; never more than a page (at a page's
    top it would make a blank one)."""
    return CondPageBreak(min(height, TEXT_H - 1))


def _height(flowable: Flowable) -> float:
    _, height = flowable.wrap(TEXT_W, TEXT_H)
    return height + flowable.getSpaceBefore() + flowable.getSpaceAfter()


def _paragraph(block: doc.Paragraph, keys: Keys) -> tuple[list[Flowable], float]:
    kind = block.kind if block.kind in ("lead", "note") else "text"
    text = escape(("Note: " if kind == "note" else "") + block.text)
    paragraph = Paragraph(text + keys.details(block.link), STYLES[kind])
    return [paragraph], min(_height(paragraph), 3 * STYLES[kind].leading)


def _cap(widths: list[float], room: float) -> float:
    """The width c where columns cut to min(width, c) just fill `room`: widest cut first."""
    ordered = sorted(widths)
    for i, width in enumerate(ordered):
        cap = (room - sum(ordered[:i])) / (len(ordered) - i)
        if cap <= width:
            return cap
    return ordered[-1]


def _cut(text: str, font: str, size: float, width: float) -> str:
    """`text` cut so it, with a trailing "…", is at most `width` wide (by hand: ReportLab
    draws a string cell as it is, over its neighbours if too wide)."""
    full = pdfmetrics.stringWidth(text, font, size)
    if full <= width:
        return text
    text = text[:int(len(text) * width / full) + 1]  # about right; then a character at a time
    while len(text) > 1 and pdfmetrics.stringWidth(text + "…", font, size) > width:
        text = text[:-1]
    return text + "…"


def _fit(grid: list[list[str]], fonts: list[str]) -> tuple[list[list[str]], list[float], float]:
    """By hand, as platypus never shrinks a table's font: the font size that fits the table to
    the text width; if even the smallest is too wide, the widest cells cut. Returns the grid,
    the columns' text widths and the size. Widths are measured at 1 pt, once per distinct cell:
    a reference report has tens of thousands of cells."""
    natural = [max(pdfmetrics.stringWidth(cell, font, 1) for cell, font in set(zip(column, fonts)))
               for column in zip(*grid)]
    padding = 2 * CELL_PAD * len(natural)
    size = max(TABLE_SIZES[1], min(TABLE_SIZES[0], TEXT_W / (sum(natural) + padding)))
    widths = [width * size for width in natural]
    room = TEXT_W - padding * size
    if sum(widths) > room:
        cap = max(_cap(widths, room), pdfmetrics.stringWidth("xx…", SANS, size))
        widths = [min(width, cap) for width in widths]
        grid = [[_cut(cell, font, size, width) for cell, width in zip(row, widths)]
                for row, font in zip(grid, fonts)]
    return grid, widths, size


def _table_style(block: doc.Table, size: float) -> TableStyle:
    leading = size * 1.25
    commands = [("FONT", (0, 0), (-1, -1), SANS, size, leading),
                ("FONT", (0, 0), (-1, 0), BOLD, size, leading),  # the header
                ("LEFTPADDING", (0, 0), (-1, -1), CELL_PAD * size),
                ("RIGHTPADDING", (0, 0), (-1, -1), CELL_PAD * size),
                ("TOPPADDING", (0, 0), (-1, -1), 1), ("BOTTOMPADDING", (0, 0), (-1, -1), 1),
                ("LINEABOVE", (0, 0), (-1, 0), 0.6, colors.grey),
                ("LINEBELOW", (0, 0), (-1, 0), 0.6, colors.grey),
                ("LINEBELOW", (0, -1), (-1, -1), 0.4, colors.grey)]
    commands += [("ALIGN", (j, 0), (j, -1), "RIGHT")
                 for j, numeric in enumerate(block.numeric) if numeric]
    for i, marked in enumerate(block.marked, start=1):
        if marked:
            commands += [("FONTNAME", (0, i), (-1, i), BOLD),
                         ("BACKGROUND", (0, i), (-1, i), MARKED_BACKGROUND)]
    return TableStyle(commands)


def _table(block: doc.Table, keys: Keys) -> tuple[list[Flowable], float]:
    if not block.columns:
        return [], 0.0
    # plain string cells (no Paragraph each): fast, and a string needs no escaping
    grid = [[str(cell).replace("\n", " ") for cell in row] for row in [block.columns, *block.rows]]
    fonts = [BOLD] + [BOLD if marked else SANS for marked in block.marked]
    grid, widths, size = _fit(grid, fonts)
    row_height = size * 1.25 + 2
    table = Table(grid, colWidths=[width + 2 * CELL_PAD * size for width in widths],
                  rowHeights=[row_height] * len(grid), repeatRows=1, hAlign="LEFT",
                  style=_table_style(block, size))
    caption_text = (escape(block.caption) + keys.details(block.link)).strip()
    caption = [Paragraph(caption_text, STYLES["caption"])] if caption_text else []
    # the caption stays with the header and the first rows; the rest may flow over pages
    start = sum(map(_height, caption)) + (1 + min(len(block.rows), ROWS_KEPT)) * row_height
    return [_keep(start), *caption, table, Spacer(0, 8)], start


def _figure(block: doc.Figure, keys: Keys) -> tuple[list[Flowable], float]:
    w_px, h_px = ImageReader(io.BytesIO(block.png)).getSize()
    caption = Paragraph(escape(block.caption), STYLES["figure caption"])
    width = min(TEXT_W, w_px / style.DPI * inch)  # the size it was drawn at, or narrower
    height = width * h_px / w_px
    room = TEXT_H - _height(caption) - 12
    if height > room:  # a very tall figure shrinks to one page
        width, height = width * room / height, room
    image = Image(io.BytesIO(block.png), width=width, height=height)
    return [KeepTogether([image, caption])], height + _height(caption)


BLOCKS = {"paragraph": _paragraph, "table": _table, "figure": _figure}


# --- sections and parts -------------------------------------------------------------------------

def _section(section: doc.Section, depth: int, level: int, keys: Keys
             ) -> tuple[list[Flowable], float]:
    """The section's flowables (heading, blocks, children) and the height of its start."""
    heading = Heading(section.title, HEADINGS[min(depth, 3)], keys.of(section), level)
    flowables: list[Flowable] = [heading]
    follows = 0.0  # the start of what comes first under the heading
    for block in section.blocks:
        parts, start = BLOCKS[block.block](block, keys)
        follows = follows or start
        flowables += parts
    for child in section.children:
        parts, start = _section(child, depth + 1, level + 1, keys)
        follows = follows or start
        flowables += [_keep(start), *parts]
    return flowables, _height(heading) + follows


def _top_sections(sections: list[doc.Section], level: int, keys: Keys) -> list[Flowable]:
    """Top-level sections, each after the first on a new page."""
    flowables: list[Flowable] = []
    for i, section in enumerate(sections):
        flowables += [PageBreak()] if i else []
        flowables += _section(section, 1, level, keys)[0]
    return flowables


def _title_block(document: doc.Document, generated: str) -> list[Flowable]:
    flowables = [Paragraph(escape(document.title), STYLES["title"])]
    if document.subtitle:
        flowables.append(Paragraph(escape(document.subtitle), STYLES["subtitle"]))
    if document.banner:
        flowables.append(Paragraph(escape(document.banner), STYLES["banner"]))
    flowables.append(Paragraph(f"Written by sfm-doe (doe report) on {escape(generated)}.",
                               STYLES["written"]))
    return flowables


def _contents(document: doc.Document, keys: Keys, appendix_key: str) -> list[Flowable]:
    flowables: list[Flowable] = [Heading("Contents", STYLES["part"], keys.unique("contents"), 0)]
    for section in document.sections:
        flowables.append(Paragraph(keys.link(keys.of(section), section.title),
                                   STYLES["contents"]))
    if document.appendix:
        flowables.append(Paragraph(keys.link(appendix_key, "Appendix"), STYLES["contents"]))
        for section in document.appendix:
            flowables.append(Paragraph(keys.link(keys.of(section), section.title),
                                       STYLES["contents child"]))
    return flowables


def _story(document: doc.Document, generated: str, part: str, pages: dict[str, int]
           ) -> list[Flowable]:
    keys = Keys()
    full = part == "full"
    if document.summary:
        keys.add([document.summary])
    if full:
        keys.add(document.sections)
        keys.add(document.appendix)
    appendix_key = keys.unique("appendix") if full and document.appendix else ""
    story = _title_block(document, generated)
    if document.summary:
        story += _section(document.summary, 1, 0, keys)[0]
        if not full:
            return story
        story.append(PageBreak())
    story += _contents(document, keys, appendix_key)
    if not full:
        return story
    if document.sections:
        story += [PageBreak(), PageMark("body", pages),
                  *_top_sections(document.sections, 0, keys)]
    if document.appendix:  # the first appendix section follows the part's heading
        story += [PageBreak(), PageMark("appendix", pages),
                  Heading("Appendix", STYLES["part"], appendix_key, 0),
                  *_top_sections(document.appendix, 1, keys)]
    return story


def _counts(pages: dict[str, int], total: int) -> dict[str, int]:
    """Pages per part, from the page each part starts on (the summary's part: all before the
    body, title block and contents included)."""
    starts = sorted(pages.items(), key=lambda item: item[1]) + [("end", total + 1)]
    counts = {"summary": 0, "body": 0, "appendix": 0}
    for (name, start), (_, end) in zip(starts, starts[1:]):
        counts[name] = end - start
    return counts | {"total": total}


@contextmanager
def _binary_streams():
    """Streams written as binary, not ASCII85-encoded (ReportLab's default, for 7-bit channels
    no PDF travels through today): without the optional C accelerator (rl_accel), encoding
    the figures' pixels in Python was a third of the writing time; the file is a fifth smaller.
    A ReportLab setting is global: restored after the write."""
    before, rl_config.useA85 = rl_config.useA85, 0
    try:
        yield
    finally:
        rl_config.useA85 = before


def write_pdf(document: doc.Document, target, generated: str, part: str = "full"
              ) -> dict[str, int]:
    """Write the document to `target` (a path or a binary file object); part "full" or
    "summary" (the title block and the summary alone).
    Returns page counts: {"summary": n, "body": n, "appendix": n, "total": n}."""
    if part not in ("full", "summary"):
        raise ValueError(f"part: unknown part '{part}' (allowed: full, summary)")
    _register_fonts()
    pages = {"summary": 1}
    last = [0]

    def footer(canvas, _):
        canvas.saveState()
        canvas.setFont(SANS, 7)
        canvas.setFillColor(colors.Color(0.4, 0.4, 0.4))
        number = canvas.getPageNumber()
        canvas.drawCentredString(PAGE_W / 2, MARGIN / 2, f"{document.title} — page {number}")
        canvas.restoreState()
        last[0] = number
        canvas.showOutline()  # viewers open with the bookmarks shown

    frame = Frame(MARGIN, MARGIN, TEXT_W, TEXT_H, 0, 0, 0, 0, id="text")
    template = BaseDocTemplate(target if hasattr(target, "write") else str(target),
                               pagesize=A4, title=document.title, author="sfm-doe",
                               creator="sfm-doe",
                               pageTemplates=[PageTemplate("page", [frame], onPage=footer)])
    with _binary_streams():
        template.build(_story(document, generated, part, pages))
    return _counts(pages, last[0])
