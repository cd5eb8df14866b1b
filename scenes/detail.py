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


def _atlas(pyramid: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A tile's mip levels side by side in one image, each with a one-texel border copied from
    its opposite edge (so bilinear sampling wraps), then a single zero texel standing for "past
    the last level". Returns the atlas, each level's x offset and each level's side."""
    levels = [*pyramid, np.zeros((1, 1), np.float32)]
    sides = [level.shape[0] for level in levels]
    atlas = np.zeros((sides[0] + 2, sum(side + 2 for side in sides)), np.float32)
    offsets, x = [], 0
    for level, side in zip(levels, sides):
        atlas[:side + 2, x:x + side + 2] = np.pad(level, 1, mode="wrap")
        offsets.append(x + 1)
        x += side + 2
    return atlas, np.array(offsets, np.float32), np.array(sides, np.float32)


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
    along_x = ~flat & (ax >= ay)
    a = np.where(flat | ~along_x, points[..., 0], points[..., 1])
    b = np.where(flat, points[..., 1], points[..., 2])
    return a, b


def surface_relief(points, normals, footprint, seed: int) -> np.ndarray:
    """Relative albedo change d (H, W) float32 at world `points` (H, W, 3) on surfaces of unit
    `normals` (H, W, 3), each pixel covering `footprint` (H, W) metres of surface.

    Each pixel blends the two mip levels around L = log2(footprint / TEXEL_M) (trilinear
    filtering): level floor(L) with weight 1 - frac(L), the next with frac(L); past the last
    level the detail fades out (the atlas's zero texel)."""
    a, b = _plane_coordinates(points, normals)
    level = np.maximum(np.log2(np.maximum(footprint, 1e-6) / TEXEL_M), 0).astype(np.float32)
    total = np.zeros(footprint.shape, np.float32)
    if level.min() >= MAX_LEVEL + 1:          # every pixel too coarse: no relief, skip the work
        return total
    for (atlas, offsets, sides), (size, angle) in zip(relief_atlases(seed), TILES):
        zero = len(sides) - 1
        lower = np.minimum(level.astype(np.int32), zero)
        frac = np.clip(level - lower, 0, 1)
        c, s = float(np.cos(angle)), float(np.sin(angle))
        u, v = c * a + s * b, -s * a + c * b                           # metres along the tile
        for index, weight in ((lower, 1 - frac), (np.minimum(lower + 1, zero), frac)):
            side = sides[index]
            scale = side / np.float32(size * TEXEL_M)
            map_x = offsets[index] + np.mod(u * scale, side)
            map_y = 1 + np.mod(v * scale, side)
            total += weight * cv2.remap(atlas, map_x, map_y, cv2.INTER_LINEAR)
    return total
