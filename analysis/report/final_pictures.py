"""The final-model section's pictures of the mesh (`doe reconstruct`'s pictures/): the three
views side by side in one figure, and each further block's view in another."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from PIL import Image

from .document import Figure

PER_ROW = 3          # block pictures side by side; more go on further rows
GAP = 8              # pixels of white between pictures


def side_by_side(paths: list[Path], per_row: int = PER_ROW) -> bytes:
    """The PNGs in rows of `per_row`, on white, as one PNG: one figure keeps the views of a
    model together on a PDF page, where three full-width figures would take two pages."""
    images = [np.asarray(Image.open(path).convert("RGB")) for path in paths]
    height = max(image.shape[0] for image in images)
    width = max(image.shape[1] for image in images)
    columns = min(per_row, len(images))
    rows = -(-len(images) // columns)
    sheet = np.full((rows * height + (rows - 1) * GAP, columns * width + (columns - 1) * GAP, 3),
                    255, np.uint8)
    for index, image in enumerate(images):
        top, left = (index // columns) * (height + GAP), (index % columns) * (width + GAP)
        sheet[top:top + image.shape[0], left:left + image.shape[1]] = image
    buffer = io.BytesIO()
    Image.fromarray(sheet).save(buffer, format="PNG")
    return buffer.getvalue()


def picture_figures(pictures: dict | None) -> list[Figure]:
    """The figures of a summary's `pictures` (reconstruct.summary): none when the pictures
    stage did not run (no mesh)."""
    pictures = pictures or {}
    figures = []
    views = pictures.get("views", [])
    if views:
        names = ", ".join(name for name, _ in views)
        model = str(pictures.get("model") or "")
        colours = (f"with its texture ({model})" if model.endswith(".obj") else
                   f"in its vertex colours from the original images ({model or 'the mesh'})")
        figures.append(Figure(
            side_by_side([path for _, path in views], per_row=len(views)),
            f"The final mesh ({names}), {colours}; red dots: the cameras of the registered "
            f"images (a ring: hidden behind the model). The files are in pictures/ of the "
            f"output.", "pictures of the final mesh"))
    blocks = pictures.get("blocks", [])
    if blocks:
        names = ", ".join(name for name, _ in blocks)
        figures.append(Figure(side_by_side([path for _, path in blocks]),
                              f"The other blocks' meshes ({names}), from above at an angle, "
                              f"with their cameras.", "pictures of the other blocks"))
    return figures
