"""The report as plain data: sections of paragraphs, tables and figures.

Both writers (HTML and PDF) render the same Document, so the two files cannot drift apart in
content. Text here is raw user-facing text; escaping is the HTML writer's job.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar


@dataclass
class Paragraph:
    block: ClassVar[str] = "paragraph"
    text: str
    kind: str = "text"  # text | note (a plain-word caveat) | lead (a summary line)
    link: str = ""      # anchor of the section this line sums up ("details" link to it)


@dataclass
class Table:
    block: ClassVar[str] = "table"
    columns: list[str]
    rows: list[list[str]]
    caption: str = ""
    marked: list[bool] | None = None  # rows to emphasise (significant terms, the best choice)
    numeric: list[bool] | None = None  # right-align these columns
    link: str = ""  # anchor of the section the table sums up

    def __post_init__(self):
        self.marked = self.marked or [False] * len(self.rows)
        self.numeric = self.numeric or [False] * len(self.columns)


@dataclass
class Figure:
    block: ClassVar[str] = "figure"
    png: bytes
    caption: str
    alt: str = ""


@dataclass
class Section:
    title: str
    blocks: list = field(default_factory=list)
    children: list["Section"] = field(default_factory=list)
    anchor: str = ""

    def add(self, *blocks) -> "Section":
        self.blocks.extend(b for b in blocks if b is not None)
        return self


@dataclass
class Document:
    """`summary` comes first (HTML top, PDF pages 1-2), then `sections` (the body), then the
    `appendix` (HTML: collapsed; PDF: the last pages)."""

    title: str
    subtitle: str
    banner: str | None  # shown on top when the study is not finished
    sections: list[Section]
    summary: Section | None = None
    appendix: list[Section] = field(default_factory=list)

    def parts(self) -> list[tuple[str, list[Section]]]:
        """("summary" | "body" | "appendix", its sections), the empty parts left out."""
        parts = [("summary", [self.summary] if self.summary else []), ("body", self.sections),
                 ("appendix", self.appendix)]
        return [(name, sections) for name, sections in parts if sections]
