"""What water and the camera do to a rendered frame, in linear light.

Image formation (per channel c, range z from the camera):
    I_c = J_c e^(-beta_D_c z) + B_inf_c (1 - e^(-beta_B_c z))
with J the scene radiance: albedo times ambient light (sunlight filtered by the water column
above, modulated by caustics on up-facing surfaces) plus an optional strobe. Then forward-scatter
blur growing with range, marine snow, vignetting, auto-exposure, sensor noise, white balance and
the camera's own noise reduction. The albedo carries millimetre relief
(scenes.detail) on top of the textures.
"""

from __future__ import annotations

import functools

import cv2
import numpy as np

from . import detail

_SRGB_TO_LINEAR = np.where(np.arange(256) / 255 <= 0.04045, np.arange(256) / 255 / 12.92,
                           ((np.arange(256) / 255 + 0.055) / 1.055) ** 2.4).astype(np.float32)
_ENCODE_STEPS = 4096
_LINEAR_TO_SRGB = np.round(255 * np.where(
    np.linspace(0, 1, _ENCODE_STEPS) <= 0.0031308, 12.92 * np.linspace(0, 1, _ENCODE_STEPS),
    1.055 * np.linspace(0, 1, _ENCODE_STEPS) ** (1 / 2.4) - 0.055)).astype(np.uint8)


def to_linear(srgb: np.ndarray) -> np.ndarray:
    """uint8 sRGB -> float32 linear in [0, 1]."""
    return _SRGB_TO_LINEAR[srgb]


def to_srgb(linear: np.ndarray) -> np.ndarray:
    """float linear -> uint8 sRGB, clipping at 0 and 1."""
    index = linear * np.float32(_ENCODE_STEPS - 1)       # in place from here: fewer temporaries
    index += 0.5
    np.clip(index, 0, _ENCODE_STEPS - 1, out=index)
    return np.take(_LINEAR_TO_SRGB, index.astype(np.uint16))


def pixel_rays(K_cv: np.ndarray, size) -> np.ndarray:
    """Camera-frame rays (H, W, 3) float32 with z = 1, one through each pixel centre. Read-only
    and made once per camera: every frame of a set shares it."""
    return _pixel_rays(tuple(np.asarray(K_cv, np.float64).ravel()), tuple(size))


@functools.lru_cache(maxsize=4)
def _pixel_rays(K_cv: tuple, size: tuple) -> np.ndarray:
    width, height = size
    xs, ys = np.meshgrid(np.arange(width, dtype=np.float32), np.arange(height, dtype=np.float32))
    Kinv = np.linalg.inv(np.reshape(K_cv, (3, 3))).astype(np.float32)
    rays = np.stack([Kinv[0, 0] * xs + Kinv[0, 1] * ys + Kinv[0, 2],
                     Kinv[1, 1] * ys + Kinv[1, 2], np.ones_like(xs)], axis=-1)
    rays.flags.writeable = False
    return rays


@functools.lru_cache(maxsize=4)
def _caustic_band(size: int, cells: float) -> np.ndarray:
    """The ring of spatial frequencies (size, size) float64 around `cells` cycles per tile."""
    fy, fx = np.meshgrid(np.fft.fftfreq(size) * size, np.fft.fftfreq(size) * size, indexing="ij")
    radius = np.hypot(fx, fy)
    return np.exp(-((radius - cells) / (0.35 * cells)) ** 2)


def caustic_tile(rng, size: int = 256, cells: float = 7.0) -> np.ndarray:
    """A periodic pattern of bright curved lines, mean 1: zero crossings of band-limited noise
    (the band's spectrum with uniformly random phases).

    The tile spans one metre of floor; a new tile per frame makes the light move between images."""
    band = _caustic_band(size, cells)
    phase = 2 * np.pi * rng.uniform(0, 1, (size, size))
    spectrum = np.empty(band.shape, np.complex128)      # band e^(i phase), without complex exp
    spectrum.real, spectrum.imag = band * np.cos(phase), band * np.sin(phase)
    field = np.real(np.fft.ifft2(spectrum))
    field /= field.std()
    lines = 0.4 + np.exp(-(field / 0.3) ** 2) + 0.3 * np.exp(-(field / 0.8) ** 2)
    return (lines / lines.mean()).astype(np.float32)


def ambient_light(params: dict, water: dict) -> np.ndarray:
    """Sunlight after the water column above the floor (RGB, linear)."""
    return np.exp(-np.asarray(water["kd_down"], np.float32) * params["water_depth"])


def _channel_sum(image: np.ndarray, weights=(1.0, 1.0, 1.0)) -> np.ndarray:
    """sum_c weights[c] image[..., c]: (H, W, 3) -> (H, W) float32. cv2.transform does it
    several times faster than numpy's reductions or matmul over a last axis of 3."""
    return cv2.transform(image, np.float32([weights]))


def ray_lengths(rays: np.ndarray) -> np.ndarray:
    """|ray| (H, W) float32 of rays (H, W, 3)."""
    return np.sqrt(_channel_sum(rays * rays))


def _depths(view) -> np.ndarray:
    """Depth (H, W) float32 along the optical axis to the surface at each pixel, 0 where none."""
    return np.divide(np.float32(1), view.inv_depth, out=np.zeros_like(view.inv_depth),
                     where=view.inv_depth > 0)


def _ranges(depth: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Range (H, W) to depth `depth` along rays with z = 1 and lengths `lengths`: depth times
    length; inf where depth is 0 (no surface)."""
    return np.where(depth > 0, depth * lengths, np.float32(np.inf))


def _world_points(rays, depth, R, t) -> np.ndarray:
    """World coordinates (H, W, 3) float32 of the surface seen at each pixel (the camera centre
    where depth is 0): X = R^T (depth ray - t), one affine cv2.transform of the camera points."""
    camera = cv2.merge([rays[..., i] * depth for i in range(3)])
    to_world = np.column_stack([R.T, -R.T @ t]).astype(np.float32)
    return cv2.transform(camera, to_world)


def surface_ranges(view, rays) -> np.ndarray:
    """Range (H, W) float32 in metres along each pixel's ray to the surface it sees (inf: none)."""
    return _ranges(_depths(view), ray_lengths(rays))


def _linear_planes(srgb: np.ndarray) -> list:
    """uint8 sRGB (H, W, 3) -> its three channels as float32 linear planes (H, W)."""
    return [cv2.LUT(plane, _SRGB_TO_LINEAR) for plane in cv2.split(srgb)]


def radiance(view, scene, rays, R, t, params, water, rng) -> tuple[np.ndarray, np.ndarray]:
    """Scene radiance J (3, H, W) float32, one plane per channel, at the surfaces, and the
    range (H, W) to them (inf: none). Planes, not (H, W, 3): per-pixel factors then multiply
    whole rows, where numpy's broadcasting over a last axis of 3 is several times slower."""
    depth, lengths = _depths(view), ray_lengths(rays)
    ranges = _ranges(depth, lengths)
    table = np.array([q.normal for q in scene.quads] + [(0.0, 0.0, 1.0)], np.float32)
    normals = np.take(table, view.quad_id, axis=0)          # quad_id -1 (none): the last row
    normal_z = normals[..., 2]
    light = 0.45 + 0.55 * np.clip(normal_z, 0, 1)          # skylight reaches up-facing faces best
    points = _world_points(rays, depth, R, t)
    relief = _relief(view, rays, R, ranges, lengths, normals, points, params)
    strength = params["caustics"] * water["caustics"]
    if strength > 0:
        light *= 1 + strength * (_caustics(points, rng) - 1) * np.clip(normal_z, 0, 1)
    albedo = _linear_planes(view.albedo)
    shade = light * (1 + relief)
    J = np.stack([plane * (shade * sun) for plane, sun in zip(albedo, ambient_light(params, water))])
    if params["strobe"] > 0:
        J += np.stack(albedo) * _strobe(lengths, ranges, params["strobe"], water)
    return J, ranges


def _caustics(points, rng) -> np.ndarray:
    """A new caustic tile (caustic_tile) laid on the world (x, y) of each pixel: (H, W)."""
    tile = caustic_tile(rng)
    cells = tile.shape[0]
    map_x = detail.wrap(points[..., 0] * np.float32(cells), cells)
    map_y = detail.wrap(points[..., 1] * np.float32(cells), cells)
    return cv2.remap(tile, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)


def _relief(view, rays, R, ranges, lengths, normals, points, params) -> np.ndarray:
    """The millimetre detail (scenes.detail) at each pixel, scaled by its material's relief.

    A pixel's footprint on the surface is its angular size times the range, stretched by the
    obliquity 1 / |cos| (capped at 5x, where the detail has long been averaged away), with
    cos = (R^T ray) . n / |ray|."""
    pixel_angle = float(abs(rays[0, 1, 0] - rays[0, 0, 0]))
    world_rays = cv2.transform(rays, np.ascontiguousarray(R.T, np.float32))
    dot = _channel_sum(world_rays * normals)
    cosine = np.maximum(np.abs(dot) / lengths, 0.2)
    footprint = np.where(np.isfinite(ranges), ranges, np.float32(1e3)) * pixel_angle / cosine
    d = detail.surface_relief(points, normals, footprint, params["seed"])
    return np.clip(d * (view.relief * np.float32(1 / 255)), -0.9, None)


def _strobe(lengths, ranges, power, water) -> np.ndarray:
    """A camera-mounted light (3, H, W): inverse-square falloff, attenuated on its way out,
    cos^3 beam (cos = 1 / |ray| for rays with z = 1)."""
    r = np.where(np.isfinite(ranges), ranges, np.float32(1e3))
    falloff = power * 0.2 * (1 / lengths) ** 3 / np.maximum(r, 0.1) ** 2
    beta = np.asarray(water["beta_D"], np.float32)
    return np.stack([falloff * cv2.exp(-b * r) for b in beta])


def through_water(J, ranges, rays, R, params, water) -> np.ndarray:
    """I = J e^(-beta_D z) + B (1 - e^(-beta_B z)) on planes (3, H, W); B is lit by the ambient
    light and is a little brighter looking up than looking down, as in open water."""
    r = np.where(np.isfinite(ranges), ranges, np.float32(1e4))
    up = _channel_sum(rays, R[:, 2]) / ray_lengths(rays)   # world z of the unit ray
    veil = 0.75 + 0.5 * np.clip(up, -0.5, 1)
    B = np.asarray(water["B_inf"], np.float32) * ambient_light(params, water)
    out = np.empty_like(J)
    for c, (beta_D, beta_B) in enumerate(zip(water["beta_D"], water["beta_B"])):
        direct, back = cv2.exp(np.float32(-beta_D) * r), 1 - cv2.exp(np.float32(-beta_B) * r)
        out[c] = J[c] * direct + (B[c] * veil) * back
    return out


def forward_scatter(image, ranges, water) -> np.ndarray:
    """Blur whose width grows with range: blend three blur levels by each pixel's range.
    On planes (3, H, W); a pixel at p = range / reference in [0, 2] takes the tent weights
    max(1 - p, 0), 1 - |1 - p| and max(p - 1, 0) of the sharp, blurred and more blurred image."""
    width = image.shape[2]
    finite = ranges[ranges < np.inf]                        # ranges are > 0 where finite
    reference = float(np.percentile(finite, 75)) if finite.size else 1.0
    sigmas = [water["forward_scatter"] * width * reference * k for k in (1.0, 2.0)]
    position = np.clip(np.where(np.isfinite(ranges), ranges, 3 * reference) / reference, 0, 2)
    sharp, far = np.maximum(1 - position, 0), np.maximum(position - 1, 0)
    middle = 1 - sharp - far
    out = np.empty_like(image)
    for c, plane in enumerate(image):
        blurred = _blurred(plane, [max(s, 0.3) for s in sigmas])
        out[c] = plane * sharp + blurred[0] * middle + blurred[1] * far
    return out


# px: blurred this much, a plane has no detail left that halving its resolution would alias (its
# spectrum is down by e^-11 at half the Nyquist frequency), so wider blurs can go on at half size
_SMOOTH = 3.0


def _blurred(plane, sigmas) -> list:
    """`plane` (H, W) float32 Gaussian-blurred by each of the increasing `sigmas` (px).

    A blur of std s costs O(s) per pixel, and forward scatter in far views reaches s ~ 50 px.
    So a blur wider than 2 _SMOOTH, or one that can start from a layer already blurred by at
    least _SMOOTH, adds its remaining variance at half resolution (_widen); narrower ones are
    exact. The difference from exact blurs is ~0.1 % of the value at most."""
    layers, base = [], None          # base: the widest layer blurred by >= _SMOOTH, its std
    for sigma in sigmas:
        if base is None and sigma > 2 * _SMOOTH:
            base = (cv2.GaussianBlur(plane, (0, 0), _SMOOTH), _SMOOTH)
        layer = cv2.GaussianBlur(plane, (0, 0), sigma) if base is None else _widen(*base, sigma)
        layers.append(layer)
        if sigma >= _SMOOTH:
            base = (layer, sigma)
    return layers


def _widen(smooth, have: float, sigma: float) -> np.ndarray:
    """A plane already Gaussian-blurred by `have` >= _SMOOTH px, blurred on to std `sigma`:
    2x2 area downsampling (variance 1/4 px^2), the rest of the variance sigma^2 - have^2 - 1/4
    as a Gaussian at half size, bicubic upsampling."""
    height, width = smooth.shape
    small = cv2.resize(smooth, None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA)
    rest = np.sqrt(max(sigma ** 2 - have ** 2 - 0.25, 0.0)) / 2     # in half-size pixels
    if rest > 0.1:
        small = cv2.GaussianBlur(small, (0, 0), rest)
    return cv2.resize(small, (width, height), interpolation=cv2.INTER_CUBIC)


def marine_snow(image, ranges, focal: float, params, water, rng) -> np.ndarray:
    """Bright particles of 1-4 mm floating 0.15-2.5 m from the lens, new in every frame; those
    farther than the surface behind them are hidden, near ones are large and defocused.
    On planes (3, H, W)."""
    height, width = image.shape[1:]
    count = int(water["snow"] * width * height / 1e6)
    alpha = np.zeros((height, width), np.float32)
    xs, ys = rng.uniform(0, width, count), rng.uniform(0, height, count)
    distance = rng.uniform(0.15, 2.5, count)
    size = rng.uniform(0.001, 0.004, count)
    # a particle's contrast fades with the water's own attenuation, like everything else seen
    # through it: in murky water only the nearest flakes stand out
    beta = max(0.5, float(np.mean(water["beta_D"])))
    strength = rng.uniform(0.3, 0.9, count) * np.exp(-beta * distance)
    for x, y, d, s, a in zip(xs, ys, distance, size, strength):
        if d < ranges[int(y), int(x)]:
            radius = min(max(float(focal * s / d), 0.7), 12.0)      # scalars: no np.clip
            cv2.circle(alpha, (int(x * 16), int(y * 16)), int(radius * 16), float(a), -1,
                       cv2.LINE_AA, shift=4)
    alpha = np.clip(cv2.GaussianBlur(alpha, (0, 0), 1.0), 0, 1)
    colour = 0.6 * ambient_light(params, water) + 0.4 * image.mean(axis=(1, 2))
    return np.stack([plane * (1 - alpha) + np.float32(c) * alpha
                     for plane, c in zip(image, colour)])


def interleaved(planes: np.ndarray) -> np.ndarray:
    """Planes (3, H, W) -> an image (H, W, 3) of the same dtype."""
    return cv2.merge(list(planes))


def _noise_reduction(image, iso: float):
    """In-camera noise reduction at high ISO: a smoothing that grows with the gain. It trades
    fine detail for less grain, as real cameras do in dark water — without it the grain of the
    murkiest presets would give SIFT thousands of features that match nothing. (An edge-preserving
    bilateral filter with unsharp-mask sharpening was tried for generator version 4: it left
    half-size tiny sets too noisy to register, so this stays.)"""
    sigma = 2.5 * (iso - 1.0)
    if sigma < 0.05:
        return image
    return cv2.GaussianBlur(image, (0, 0), sigma)


@functools.lru_cache(maxsize=4)
def _vignette(height: int, width: int) -> np.ndarray:
    """The vignetting factor 1 - 0.3 r^2 (H, W, 3) float32, read-only, with r the distance from
    the image centre over half the diagonal; one per frame size."""
    yy, xx = np.mgrid[0:height, 0:width].astype(np.float32)
    r2 = ((xx - width / 2) ** 2 + (yy - height / 2) ** 2) / (0.25 * (width ** 2 + height ** 2))
    factor = np.repeat((1 - 0.3 * r2)[..., None], 3, axis=2)
    factor.flags.writeable = False
    return factor


# The frame width at which `noise` is the per-pixel noise. A narrower frame of the same field of
# view is the same sensor read out binned (or downscaled in camera): each of its pixels averages
# (NOISE_REFERENCE_WIDTH / W)^2 photosites, so its noise std falls in proportion to W. The
# default `noise` (scenes.presets) is fitted at this width to the real 1280x720 frames of a pool
# in mild turbidity: over the near floor (the bottom third, where tiles are 20 px or more across
# and flat inside) they measure 1.00-1.04 levels of 255 (skimage estimate_sigma, luminance), and
# T1 at 0.0137 measures 1.01 there after JPEG q90 (0.0130 -> 0.89, 0.0140 -> 1.07: JPEG's
# quantisation makes the figure grow faster than the noise). The whole real frame reads 1.8:
# the far floor's tile grid at the pixel scale, which no noise setting should imitate.
NOISE_REFERENCE_WIDTH = 1280


def noise_at_width(noise: float, width: int) -> float:
    """The per-pixel sensor noise std of a frame `width` pixels wide (see NOISE_REFERENCE_WIDTH)."""
    return noise * width / NOISE_REFERENCE_WIDTH


def _sensor_noise(image, scale: float, rng) -> np.ndarray:
    """Shot and read noise, std scale sqrt(max(I, 0) / 0.18 + 0.05): same shape and dtype as
    image (computed in place, to spare full-frame temporaries)."""
    sigma = np.maximum(image, 0)
    sigma /= 0.18
    sigma += 0.05
    np.sqrt(sigma, out=sigma)
    sigma *= scale
    noise = rng.standard_normal(image.shape, dtype=np.float32)
    noise *= sigma
    return noise


def expose(image, params, rng, gains=None) -> tuple[np.ndarray, np.ndarray]:
    """Vignetting, auto-exposure, shot and read noise, in-camera noise reduction, white balance:
    linear in, sRGB uint8 out.

    Noise grows with the exposure gain, as raising ISO in dark, turbid water does. `gains` are
    white-balance multipliers (RGB); None means as shot. Returns the image and the gains used."""
    image = image * _vignette(*image.shape[:2])
    luminance = float(_channel_sum(image, (0.2126, 0.7152, 0.0722)).mean())
    gain = 0.18 / max(luminance, 1e-6)
    # 3.6: the gain of a well-lit scene; capped, as the camera's own noise reduction would
    iso = float(min(np.sqrt(max(gain / 3.6, 1.0)), 2.0))   # a float: keeps the image float32
    image *= gain
    noise = noise_at_width(params["noise"], image.shape[1])
    image += _sensor_noise(image, noise * iso, rng)
    image = _noise_reduction(image, iso)
    if gains is None:
        gains = np.ones(3, np.float32)
    return to_srgb(image * gains), gains


def grey_world_gains(image) -> np.ndarray:
    """White-balance multipliers that make the mean colour neutral (a diver's custom WB)."""
    mean = image.reshape(-1, 3).mean(axis=0)
    gains = mean[1] / np.maximum(mean, 1e-6)
    return np.clip(gains, 0.2, 6.0).astype(np.float32)
