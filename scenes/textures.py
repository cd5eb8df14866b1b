"""Procedural material textures: pure functions of a numpy Generator and a shape.

Every texture is float32 sRGB in [0, 1], shape (H, W, 3), RGB order. They carry structure at
several scales on purpose: SfM may see these images at 1/4 of their size, so besides the fine
grain (tesserae, pores) there must be blobs and bands tens of centimetres across.
"""

from __future__ import annotations

import cv2
import numpy as np

# sRGB albedos of the materials of a Roman room (marble, tuff, basalt, brick, sand, algae).
PALETTE = {
    "marble": (0.86, 0.84, 0.78), "grey_marble": (0.62, 0.62, 0.60), "tuff": (0.70, 0.62, 0.45),
    "basalt": (0.22, 0.22, 0.23), "brick": (0.62, 0.33, 0.22), "red_marble": (0.60, 0.30, 0.26),
    "giallo": (0.80, 0.66, 0.36), "sand": (0.74, 0.68, 0.54), "algae": (0.28, 0.34, 0.16),
    "mortar": (0.58, 0.56, 0.50), "dark": (0.12, 0.11, 0.10),
}


def value_noise(rng: np.random.Generator, shape, cell: float) -> np.ndarray:
    """Smooth noise with features about `cell` pixels across; float32, mean 0, std about 0.5."""
    height, width = shape
    cell = max(float(cell), 1.0)
    grid = rng.standard_normal((int(height / cell) + 4, int(width / cell) + 4)).astype(np.float32)
    big = cv2.resize(grid, (int(grid.shape[1] * cell), int(grid.shape[0] * cell)),
                     interpolation=cv2.INTER_CUBIC)
    off = int(cell)  # skip the border cell, where cubic interpolation runs out of neighbours
    return np.ascontiguousarray(big[off:off + height, off:off + width]) * 0.5


def fbm(rng, shape, cell: float, octaves: int = 4, gain: float = 0.55) -> np.ndarray:
    """Fractal sum of value noise, coarsest octave `cell` pixels; normalised to std 1."""
    total = np.zeros(shape, np.float32)
    for octave in range(octaves):
        total += value_noise(rng, shape, cell / 2 ** octave) * gain ** octave
    return total / max(float(total.std()), 1e-6)


def blend_mask(field: np.ndarray, fraction: float, softness: float = 0.15) -> np.ndarray:
    """A soft mask covering about `fraction` of the area where `field` is highest."""
    if fraction <= 0:
        return np.zeros_like(field)
    if fraction >= 1:
        return np.ones_like(field)
    threshold = np.quantile(field[::4, ::4], 1.0 - fraction)
    return np.clip((field - threshold) / softness + 0.5, 0, 1).astype(np.float32)


def _colour(name, jitter=None) -> np.ndarray:
    base = np.array(PALETTE[name], np.float32)
    return base if jitter is None else np.clip(base * jitter, 0, 1)


def _shade(colour, field, amount) -> np.ndarray:
    """colour (3,) modulated by a scalar field: (H, W, 3)."""
    return colour[None, None, :] * (1 + amount * field[..., None])


def _mix(under, over, mask) -> np.ndarray:
    if np.isscalar(mask):
        return under + (over - under) * np.float32(mask)
    return under + (over - under) * mask[..., None]


def sand(rng, shape, ppm: float) -> np.ndarray:
    """Low-contrast sand: faint ripples about 8 cm apart, large soft patches and grain."""
    height, width = shape
    y, x = np.mgrid[0:height, 0:width].astype(np.float32) / ppm
    angle = rng.uniform(0, np.pi)
    warp = fbm(rng, shape, 0.5 * ppm, 3)
    wavelength = max(0.08, 5.0 / ppm)   # coarse seabed textures would alias 8 cm ripples
    ripples = np.sin((x * np.cos(angle) + y * np.sin(angle)) * 2 * np.pi / wavelength + 1.5 * warp)
    field = 0.05 * ripples + 0.07 * fbm(rng, shape, 0.6 * ppm, 3) + 0.04 * value_noise(rng, shape, 1.5)
    return _shade(_colour("sand"), field, 1.0)


def algae(rng, shape, ppm: float) -> np.ndarray:
    """Green-brown tufts: dark and light clumps a few centimetres across."""
    tufts = fbm(rng, shape, 0.04 * ppm, 3)
    colour = _shade(_colour("algae"), tufts, 0.35)
    brown = _shade(np.array((0.35, 0.28, 0.16), np.float32), tufts, 0.3)
    return _mix(colour, brown, blend_mask(fbm(rng, shape, 0.25 * ppm, 2), 0.4))


def _hash_table(rng, size: int = 4096) -> np.ndarray:
    return rng.uniform(0, 1, size).astype(np.float32)


def _cell_random(table, i, j) -> np.ndarray:
    """A repeatable uniform value per integer cell (i, j): a lookup in a random table."""
    key = (i.astype(np.int32) * 7919 + j.astype(np.int32) * 104729) & (table.size - 1)
    return table[key]


def _slabs(rng, x, y) -> np.ndarray:
    """Opus sectile: rows of marble slabs 25-45 cm long in several colours, grey grout."""
    table = _hash_table(rng)
    row = np.floor(y / 0.3)
    offset = _cell_random(table, row, row * 0 + 7) * 0.4
    length = 0.25 + 0.2 * _cell_random(table, row, row * 0 + 3)
    col = np.floor((x + offset) / length)
    names = ("marble", "grey_marble", "giallo", "red_marble", "marble", "basalt")
    pick = (_cell_random(table, row, col) * len(names)).astype(np.int64)
    colours = np.stack([_colour(n) for n in names])[pick]
    colours *= (0.85 + 0.3 * _cell_random(table, col, row))[..., None]
    veins = np.abs(np.sin((x + 0.5 * y) * 18 + 3 * fbm(rng, x.shape, 80, 3)))
    colours *= (0.8 + 0.2 * np.clip(veins * 4, 0, 1))[..., None]
    fx = np.mod(x + offset, length) / length
    fy = np.mod(y, 0.3) / 0.3
    grout = (np.minimum(fx, 1 - fx) * length < 0.005) | (np.minimum(fy, 1 - fy) * 0.3 < 0.005)
    colours[grout] = _colour("mortar") * 0.6
    return colours


def _mosaic(rng, x, y, panel) -> tuple[np.ndarray, np.ndarray]:
    """A tessellated emblema: banded border, black diamonds and red dots on white; and its mask."""
    x0, y0, x1, y1 = panel
    size = 0.025
    ti, tj = np.floor((x - x0) / size), np.floor((y - y0) / size)
    edge = np.minimum.reduce([ti, tj, np.floor((x1 - x) / size), np.floor((y1 - y) / size)])
    u, v = np.mod(ti, 14) - 6.5, np.mod(tj, 14) - 6.5
    index = np.where(np.abs(u) + np.abs(v) < 5, 1, 0)                      # black diamond
    index = np.where(np.abs(u) + np.abs(v) < 1.5, 2, index)                # red dot in it
    index = np.where(edge < 8, np.select([edge < 2, edge < 4, edge < 6], [1, 0, 2], 1), index)
    table = _hash_table(rng)
    palette = np.stack([_colour("marble"), _colour("basalt"), _colour("red_marble")])
    colours = palette[index] * (0.85 + 0.3 * _cell_random(table, ti, tj))[..., None]
    fx, fy = np.mod(x - x0, size) / size, np.mod(y - y0, size) / size
    gap = (np.minimum(fx, 1 - fx) < 0.1) | (np.minimum(fy, 1 - fy) < 0.1)
    colours[gap] *= 0.55
    missing = blend_mask(fbm(rng, x.shape, 60, 3), 0.12, 0.05)              # lost tesserae
    colours = _mix(colours, _shade(_colour("mortar"), value_noise(rng, x.shape, 3), 0.1), missing)
    inside = ((x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)).astype(np.float32)
    return colours, inside


def _window(x, y, rect):
    """Index slices of the texels of the grids x (columns) and y (rows) that fall inside rect."""
    x0, y0, x1, y1 = rect
    cols = np.nonzero((x[0] >= x0) & (x[0] <= x1))[0]
    rows = np.nonzero((y[:, 0] >= y0) & (y[:, 0] <= y1))[0]
    return slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1)


# How much millimetre relief (scenes.detail) a material carries, rough worked stone = 1: sand's
# grains are far below a pixel and its shell grit is sparse; algae tufts are soft.
RELIEF = {"stone": 1.0, "sand": 0.35, "algae": 0.6}


def floor(rng, x, y, *, interior, panel, sand_cover: float, algae_cover: float,
          ppm: float) -> tuple[np.ndarray, np.ndarray]:
    """The room's floor seen from above; x, y are the world coordinates (m) of each texel.
    Returns the sRGB colours (H, W, 3) and the relief (H, W) of each texel (see RELIEF).

    Slabs and mosaic are computed only inside the room (outside there is only seabed sand),
    which halves the cost of the largest texture of a scene.
    """
    shape = x.shape
    colours = sand(rng, shape, ppm)
    rows, cols = _window(x, y, interior)
    xi, yi = x[rows, cols], y[rows, cols]
    room = _slabs(rng, xi, yi)
    prow, pcol = _window(xi, yi, panel)
    mosaic, inside_panel = _mosaic(rng, xi[prow, pcol], yi[prow, pcol], panel)
    room[prow, pcol] = _mix(room[prow, pcol], mosaic, inside_panel)
    cracks = np.clip(1 - np.abs(fbm(rng, xi.shape, 0.5 * ppm, 3)) / 0.025, 0, 1)
    room *= (1 - 0.5 * cracks)[..., None]
    drift = blend_mask(fbm(rng, xi.shape, 1.2 * ppm, 4), sand_cover, 0.25)
    colours[rows, cols] = _mix(room, colours[rows, cols], drift)
    relief = np.full(shape, RELIEF["sand"], np.float32)
    relief[rows, cols] = RELIEF["stone"] + (RELIEF["sand"] - RELIEF["stone"]) * drift
    tufts = algae(rng, shape, ppm)          # drawn before the mask: the order of the seed's draws
    growth = blend_mask(fbm(rng, shape, 0.5 * ppm, 4), algae_cover, 0.3)
    colours = _mix(colours, tufts, growth)
    relief += (RELIEF["algae"] - relief) * growth
    stains = 1 + 0.12 * fbm(rng, shape, 0.9 * ppm, 3)   # coarse-scale structure for small images
    return np.clip(colours * stains[..., None], 0, 1).astype(np.float32), relief


def wall(rng, shape, ppm: float) -> np.ndarray:
    """Opus reticulatum: a diagonal net of square tuff blocks in mortar, brick courses at the base."""
    height, width = shape
    v, u = np.mgrid[0:height, 0:width].astype(np.float32) / ppm
    p, q = (u + v) / np.sqrt(2), (u - v) / np.sqrt(2)
    size, table = 0.075, _hash_table(rng)
    pi, qi = np.floor(p / size), np.floor(q / size)
    colours = _shade(_colour("tuff"), fbm(rng, shape, 0.03 * ppm, 2), 0.12)
    colours *= (0.75 + 0.45 * _cell_random(table, pi, qi))[..., None]
    fp, fq = np.mod(p, size) / size, np.mod(q, size) / size
    mortar = np.minimum.reduce([fp, 1 - fp, fq, 1 - fq]) < 0.09
    colours[mortar] = _colour("mortar")
    base = v > (height / ppm - 0.12)                                       # brick courses
    row = np.floor(v / 0.04)
    brick = _shade(_colour("brick"), value_noise(rng, shape, 0.02 * ppm), 0.15)
    brick *= (0.8 + 0.4 * _cell_random(table, row, np.floor((u + 0.1 * np.mod(row, 2)) / 0.2)))[..., None]
    joints = (np.mod(v, 0.04) < 0.006) | (np.mod(u + 0.1 * np.mod(row, 2), 0.2) < 0.008)
    brick[joints] = _colour("mortar")
    colours = np.where(base[..., None], brick, colours)
    return _weather(rng, colours, ppm)


def stone(rng, shape, ppm: float, kind: str) -> np.ndarray:
    """The face of a loose block: porous tuff, veined marble or brick with lime crust."""
    if kind == "brick":
        colours = _shade(_colour("brick"), fbm(rng, shape, 0.05 * ppm, 3), 0.18)
    elif kind == "marble":
        height, width = shape
        v, u = np.mgrid[0:height, 0:width].astype(np.float32) / ppm
        veins = np.abs(np.sin((u - 0.7 * v) * 25 + 2.5 * fbm(rng, shape, 0.1 * ppm, 3)))
        colours = _shade(_colour("marble"), np.clip(veins * 3, 0, 1) - 1, 0.35)
    else:
        colours = _shade(_colour("tuff"), fbm(rng, shape, 0.06 * ppm, 4), 0.2)
        pores = blend_mask(value_noise(rng, shape, 0.006 * ppm), 0.08, 0.1)
        colours *= (1 - 0.45 * pores)[..., None]
    return _weather(rng, colours, ppm)


def _weather(rng, colours, ppm: float) -> np.ndarray:
    """Encrustation and algae patches, so no two blocks look alike at a coarse scale."""
    shape = colours.shape[:2]
    crust = blend_mask(fbm(rng, shape, 0.12 * ppm, 3), 0.25, 0.3)
    colours = _mix(colours, _shade(np.array((0.66, 0.64, 0.58), np.float32),
                                   value_noise(rng, shape, 0.01 * ppm), 0.2), 0.6 * crust)
    colours = _mix(colours, algae(rng, shape, ppm), blend_mask(fbm(rng, shape, 0.15 * ppm, 3), 0.2))
    return np.clip(colours, 0, 1).astype(np.float32)
