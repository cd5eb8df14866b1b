"""Look of every report figure: greyscale-safe cycles and PNG encoding.

Figures must survive a black-and-white printer, so series differ by marker, line style and
hatch as well as by grey level, never by colour alone.
"""

from __future__ import annotations

import functools
import io
import itertools

import matplotlib
import numpy as np
from PIL import Image

matplotlib.use("Agg")  # the report is written headless (CI, batch nodes); never open a window

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import AutoLocator  # noqa: E402

DPI = 110
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "*", "<", ">")
LINESTYLES = ("-", "--", ":", "-.", (0, (5, 1, 1, 1)), (0, (1, 3)))
GREYS = ("0.0", "0.45", "0.25", "0.6", "0.15", "0.35", "0.7", "0.5")
BAR_GREYS = ("0.92", "0.6", "0.35", "0.78", "0.48")
HATCHES = ("", "///", "...", "xxx", "\\\\\\", "++", "oo", "--")
BEST = "0.0"       # the best level: black, thick, filled
TIED = "0.35"      # not significantly different from the best: dark grey
DIFFERENT = "0.7"  # significantly different: light grey, dashed

RC = {
    "font.size": 8, "axes.titlesize": 9, "axes.labelsize": 8, "legend.fontsize": 7,
    "xtick.labelsize": 7, "ytick.labelsize": 7, "axes.grid": True, "grid.color": "0.88",
    "grid.linewidth": 0.6, "axes.spines.top": False, "axes.spines.right": False,
    # level and set names are user text: a `$` must print as a dollar, not start mathtext
    "text.parse_math": False, "svg.fonttype": "none",
}


def cycle(values, n: int) -> list:
    """`n` entries of `values`, repeating when there are more series than styles."""
    return list(itertools.islice(itertools.cycle(values), n))


def series_styles(n: int) -> list[dict]:
    """Distinct (marker, line style, grey) triples for `n` lines."""
    return [{"marker": m, "linestyle": ls, "color": c}
            for m, ls, c in zip(cycle(MARKERS, n), cycle(LINESTYLES, n), cycle(GREYS, n))]


def styled(draw):
    """Run a figure function under the report's rc settings (they apply while artists are made)."""
    @functools.wraps(draw)
    def wrapper(*args, **kwargs):
        with plt.rc_context(RC):
            return draw(*args, **kwargs)
    return wrapper


class InViewLocator(AutoLocator):
    """Matplotlib's default tick positions, less those outside the axis' view.

    The default locator also returns a tick past each end of the view; matplotlib makes a tick
    (lines, labels) for each and then leaves it undrawn, and ticks are half the cost of a
    report panel. The ticks shown are the same; only when fewer than two would remain are all
    kept (the label format is chosen from the ticks' spacing)."""

    def __call__(self):
        locs = super().__call__()
        low, high = sorted(self.axis.get_view_interval())
        slack = 1e-9 * (high - low)  # wider than matplotlib's own test of what it draws
        shown = locs[(locs >= low - slack) & (locs <= high + slack)]
        return shown if len(shown) >= 2 else locs


def _locate_in_view(axes) -> None:
    for ax in axes.flat:
        for axis in (ax.xaxis, ax.yaxis):
            axis.set_major_locator(InViewLocator())


SPARE = 0.35  # inches of canvas added left, right and below for labels (`to_png` cuts it off)


def new_figure(width: float, height: float, nrows: int = 1, ncols: int = 1, *,
               below: float = SPARE, **kwargs):
    """A figure whose axes are laid out as in a `width` × `height` one, on a canvas `SPARE`
    inches wider on both sides and `below` inches taller below, so that tick labels and legends
    past the axes stay on the canvas: `to_png` then needs one draw, not three."""
    grown_w, grown_h = width + 2 * SPARE, height + below
    fig, axes = plt.subplots(nrows, ncols, figsize=(grown_w, grown_h), squeeze=False, **kwargs)
    params = plt.rcParams
    fig.subplots_adjust(left=(params["figure.subplot.left"] * width + SPARE) / grown_w,
                        right=(params["figure.subplot.right"] * width + SPARE) / grown_w,
                        bottom=(params["figure.subplot.bottom"] * height + below) / grown_h,
                        top=(params["figure.subplot.top"] * height + below) / grown_h)
    _locate_in_view(axes)
    return fig, axes


PAD_INCHES = 0.08  # white border kept around a figure's content
# zlib level of the PNGs: on a report's figures (flat greys) 3 encodes a quarter faster than
# Pillow's default 6, and the files come out no larger
PNG_COMPRESSION = 3


WHITE = np.uint32(0xFFFFFFFF)  # an opaque white RGBA pixel, read as one 32-bit word


def _ink_box(pixels: np.ndarray) -> tuple[int, int, int, int] | None:
    """The pixel box (left, top, right, bottom) of everything drawn on the white canvas, plus
    the pad; None when the ink touches the canvas' edge (something may lie past it).

    Read from the pixels: asking matplotlib for the tight box lays every text out again. Each
    RGBA pixel is compared as one 32-bit word with white (a fiftieth of the time of comparing
    channels): anything not pure white, the faintest antialiased edge included, is ink."""
    ink = pixels.view(np.uint32)[..., 0] != WHITE
    rows, cols = np.flatnonzero(ink.any(axis=1)), np.flatnonzero(ink.any(axis=0))
    if not len(rows):
        return None
    height, width = ink.shape
    if rows[0] == 0 or cols[0] == 0 or rows[-1] == height - 1 or cols[-1] == width - 1:
        return None
    pad = int(round(PAD_INCHES * DPI))
    return (max(0, cols[0] - pad), max(0, rows[0] - pad), min(width, cols[-1] + 1 + pad),
            min(height, rows[-1] + 1 + pad))


def grey_if_possible(rgb: np.ndarray) -> np.ndarray:
    """The one channel of an image whose pixels are all grey (R = G = B), else the image.

    Report figures are greyscale by design (see the module docstring), so this is lossless and
    the PNG carries a third of the samples: it encodes faster, and the PDF writer, which
    decodes, hashes and compresses every figure's samples again, does a third of that work."""
    red, green, blue = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return red if np.array_equal(red, green) and np.array_equal(green, blue) else rgb


def to_png(fig) -> bytes:
    """The figure as PNG bytes, cut to its content (greyscale where it is grey); the figure is
    closed (reports make many, memory adds up).

    `savefig(bbox_inches="tight")` draws every figure twice (once to measure, once to render),
    which was a third of the report's time. Drawn once on the canvas, the content's box is
    known from that draw, and the rendered pixels are cut to it here; only a figure whose
    content spills past its canvas takes matplotlib's two-draw path."""
    buffer = io.BytesIO()
    with plt.rc_context(RC):
        fig.set_dpi(DPI)
        fig.canvas.draw()
        pixels = np.asarray(fig.canvas.buffer_rgba())
        box = _ink_box(pixels)
        if box is None:
            fig.savefig(buffer, format="png", dpi=DPI, bbox_inches="tight", pad_inches=PAD_INCHES)
        else:
            cut = pixels[box[1]:box[3], box[0]:box[2], :3]
            Image.fromarray(grey_if_possible(cut)).save(buffer, format="png",
                                                        compress_level=PNG_COMPRESSION)
    plt.close(fig)
    return buffer.getvalue()
