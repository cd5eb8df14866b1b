"""Millimetre-scale surface detail, laid on every surface at render time.

The room's textures have 320 texels per metre (3 mm each), coarser than the 1-2 mm a pixel covers
at survey range, so on their own they render soft and give SIFT too few blobs: real stone and sand
show grain, gravel, pits, scratches and encrustation down to the resolution limit. Storing that
detail in the textures would take a 10x larger floor, so it lives in two small periodic tiles of
relief (0.5 mm texels) sampled through each pixel's world coordinates. The tiles differ in period
(0.512 m and 0.384 m) and are laid at an angle to each other, so their sum never repeats within
the scene; each pixel samples the mip level whose texels match its footprint, which keeps far
surfaces from aliasing. The result multiplies the linear albedo as (1 + relief * d), with `relief`
the material's 4th texture channel (rough stone 1, sand a third of that).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import cv2
import numpy as np

TEXEL_M = 0.0005                      # 0.5 mm texels
TILES = ((1024, 0.0), (768, np.radians(33.0)))   # (texels per side, angle of the tile's axes)
# The relief fades out past level 1 (1 mm texels, pixels of 2 mm): coarser, the textures carry
# the structure, and relief seen that coarsely was measured to hurt — with it (faded past 64 mm
# or past 4 mm texels) the 6-image 480x360 set of tests/runners no longer registered at half size.
MAX_LEVEL = 1


def _band(rng, size: int, wavelength_texels: float, width: float = 0.5) -> np.ndarray:
    """Periodic band-limited noise with features about `wavelength_texels` across; std 1."""
    fy, fx = np.meshgrid(np.fft.fftfreq(size), np.fft.fftfreq(size), indexing="ij")
    radius = np.hypot(fx, fy) * wavelength_texels
    spectrum = np.exp(-(np.log(np.maximum(radius, 1e-9)) / width) ** 2)
    field = np.real(np.fft.ifft2(spectrum * np.fft.fft2(rng.standard_normal((size, size)))))
    return (field / max(field.std(), 1e-9)).astype(np.float32)


def _wrapped(draw, size: int, x: float, y: float, reach: float) -> None:
    """Call draw(x, y) and again for each periodic copy that reaches into the tile."""
    for dx in (-size, 0, size):
        for dy in (-size, 0, size):
            if -reach <= x + dx <= size + reach and -reach <= y + dy <= size + reach:
                draw(x + dx, y + dy)


def _stones(rng, size: int, count: int, radius_mm, amplitude: float) -> np.ndarray:
    """Gravel or pits: `count` soft discs of random brightness (mean about 0), radius in mm."""
    field = np.zeros((size, size), np.float32)
    for _ in range(count):
        x, y = rng.uniform(0, size, 2)
        radius = rng.uniform(*radius_mm) * 1e-3 / TEXEL_M
        value = float(amplitude * rng.uniform(-1, 1))
        _wrapped(lambda a, b: cv2.circle(field, (int(a * 4), int(b * 4)), int(radius * 4), value,
                                         -1, cv2.LINE_AA, shift=2), size, x, y, radius)
    return cv2.GaussianBlur(field, (0, 0), 0.8)


def _scratches(rng, size: int, count: int, amplitude: float) -> np.ndarray:
    """Thin straight scratches 1-8 cm long, lighter (fresh calcite) or darker (filled)."""
    field = np.zeros((size, size), np.float32)
    for _ in range(count):
        x, y = rng.uniform(0, size, 2)
        length = rng.uniform(0.01, 0.08) / TEXEL_M
        angle = rng.uniform(0, np.pi)
        dx, dy = 0.5 * length * np.cos(angle), 0.5 * length * np.sin(angle)
        value = float(amplitude * rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 1.0))
        thickness = int(rng.integers(1, 4))
        _wrapped(lambda a, b: cv2.line(field, (int((a - dx) * 4), int((b - dy) * 4)),
                                       (int((a + dx) * 4), int((b + dy) * 4)), value,
                                       thickness, cv2.LINE_AA, shift=2), size, x, y, length)
    return field


def relief_tile(rng, size: int) -> np.ndarray:
    """One periodic tile (size, size) float32 of zero-mean relative albedo change:
    grain (2-4 mm), encrustation blotches (1-3 cm), gravel (3-10 mm), pits (1-2 mm), scratches."""
    area = (size * TEXEL_M) ** 2                                 # m^2 of the tile
    grain = 0.16 * _band(rng, size, 8.0)
    crust = 0.20 * np.tanh(2.0 * _band(rng, size, 40.0)) * (0.5 + 0.5 * _band(rng, size, 120.0))
    gravel = _stones(rng, size, int(1500 * area), (1.5, 6.0), 0.5)
    pits = _stones(rng, size, int(3000 * area), (0.6, 1.5), 0.5)
    scratches = _scratches(rng, size, int(250 * area), 0.35)
    total = grain + crust + gravel + np.minimum(pits, 0) + scratches
    return (total - total.mean()).astype(np.float32)


def _pyramid(tile: np.ndarray) -> list:
    """Mip levels by 2x2 box averaging (exact for a periodic tile, no border handling)."""
    levels = [tile]
    while len(levels) <= MAX_LEVEL and levels[-1].shape[0] >= 8:
        levels.append(cv2.resize(levels[-1], None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA))
    return levels


class _Atlas(NamedTuple):
    """A tile's mip levels side by side in `image` (float32), and by level index two lookup
    tables (1, 256) float32 for cv2.LUT: its x offset in the image and its scale 2^-level, the
    factor from level-0 texel coordinates to that level's; `zero` indexes the level of zeros."""

    image: np.ndarray
    offsets: np.ndarray
    scales: np.ndarray
    zero: int


def _atlas(pyramid: list) -> _Atlas:
    """The atlas of a tile's mip levels, each with a one-texel border copied from its opposite
    edge (so bilinear sampling wraps), then one more level of zeros standing for "past the last
    level" (the next level's size, so it is addressed like the others)."""
    levels = [*pyramid, np.zeros((max(pyramid[-1].shape[0] // 2, 1),) * 2, np.float32)]
    sides = [level.shape[0] for level in levels]
    atlas = np.zeros((sides[0] + 2, sum(side + 2 for side in sides)), np.float32)
    offsets, scales = np.zeros((1, 256), np.float32), np.zeros((1, 256), np.float32)
    x = 0
    for index, (level, side) in enumerate(zip(levels, sides)):
        atlas[:side + 2, x:x + side + 2] = np.pad(level, 1, mode="wrap")
        offsets[0, index], scales[0, index] = x + 1, 0.5 ** index
        x += side + 2
    return _Atlas(atlas, offsets, scales, len(pyramid))


@functools.lru_cache(maxsize=4)
def relief_atlases(seed: int) -> tuple:
    """The tiles of a scene's seed, each as the atlas of its mip pyramid (see _atlas)."""
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence([seed, 21]).spawn(len(TILES))]
    return tuple(_atlas(_pyramid(relief_tile(rng, size))) for rng, (size, _) in zip(rngs, TILES))


def _plane_coordinates(points: np.ndarray, normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two world coordinates (m) along each pixel's surface: (x, y) on floors and tops, (y, z) or
    (x, z) on faces looking mostly along x or y."""
    ax, ay, az = (np.abs(normals[..., i]) for i in range(3))
    flat = az >= np.maximum(ax, ay)
    along_x = (ax >= ay) & ~flat
    a = np.where(along_x, points[..., 1], points[..., 0])
    b = np.where(flat, points[..., 1], points[..., 2])
    return a, b


def wrap(x: np.ndarray, period: float) -> np.ndarray:
    """x modulo period, by floor (np.mod is several times slower). Rounding can leave a result
    a hair below 0 or at `period`: sample it with a wrapped border (the atlas's one-texel
    border here, cv2.BORDER_WRAP elsewhere)."""
    return x - np.floor(x * np.float32(1 / period)) * np.float32(period)


def _mip_taps(level: np.ndarray, zero: int) -> list:
    """The two levels each pixel blends, as uint8 indices (H, W) with float32 weights: floor(L)
    with weight 1 - frac(L) and the next with frac(L), capped at `zero` (the level of zeros)."""
    lower = np.minimum(np.floor(level), np.float32(zero))     # float32: no float64 upcast
    frac = np.clip(level - lower, 0, 1)
    lower = lower.astype(np.uint8)
    return [(lower, 1 - frac), (np.minimum(lower + 1, zero).astype(np.uint8), frac)]


def surface_relief(points, normals, footprint, seed: int) -> np.ndarray:
    """Relative albedo change d (H, W) float32 at world `points` (H, W, 3) on surfaces of unit
    `normals` (H, W, 3), each pixel covering `footprint` (H, W) metres of surface.

    Each pixel blends the two mip levels around L = log2(footprint / TEXEL_M) (trilinear
    filtering): level floor(L) with weight 1 - frac(L), the next with frac(L); past the last
    level the detail fades out (the atlas's level of zeros). A tile coordinate at level k is
    the level-0 one times 2^-k: side and scale halve together, so wrapping commutes with it."""
    a, b = _plane_coordinates(points, normals)
    level = np.maximum(np.log2(np.maximum(footprint, 1e-6) / TEXEL_M), 0).astype(np.float32)
    total = np.zeros(footprint.shape, np.float32)
    if level.min() >= MAX_LEVEL + 1:          # every pixel too coarse: no relief, skip the work
        return total
    taps = {}
    for atlas, (size, angle) in zip(relief_atlases(seed), TILES):
        if atlas.zero not in taps:
            taps[atlas.zero] = _mip_taps(level, atlas.zero)
        c, s = np.float32(np.cos(angle)), np.float32(np.sin(angle))
        to_texels = np.float32(1 / TEXEL_M)
        u = wrap((c * a + s * b) * to_texels, size)       # level-0 texels along the tile
        v = wrap((c * b - s * a) * to_texels, size)
        for index, weight in taps[atlas.zero]:
            if index.min() == atlas.zero:      # only the level of zeros: nothing to add
                continue
            scale = cv2.LUT(index, atlas.scales)
            map_x = cv2.LUT(index, atlas.offsets) + u * scale
            sample = cv2.remap(atlas.image, map_x, 1 + v * scale, cv2.INTER_LINEAR)
            cv2.accumulateProduct(weight, sample, total)        # total += weight sample
    return total
