"""Named parameter sets of the generator, and the one function that turns a user's spec into the
full, normalised parameter dict (what cache keys and run ids are built from).

Everything a set depends on is in that dict; nothing else (no clock, no environment) reaches the
generator, so the dict plus GENERATOR_VERSION identifies the output bytes.
"""

from __future__ import annotations

import copy
import re

from doe.core.errors import DoeError, did_you_mean
from doe.core.markers import check_dictionary, dictionary, parse_board

LAYOUTS = ("aerial", "oblique_wall", "close_range", "far_oblique")

# Effective wide-band RGB coefficients (per metre) of the image formation model
#   I_c = J_c e^(-beta_D_c z) + B_inf_c (1 - e^(-beta_B_c z)).
# The spectral shape follows Jerlov's coastal water types 1C, 3C, 5C, 7C and 9C (N. G. Jerlov,
# "Marine Optics", Elsevier 1976; type curves as re-derived by Solonenko & Mobley, Applied Optics
# 54(17), 2015, and used for RGB image formation by Akkaynak et al., CVPR 2017 and 2018): in the
# clearer coastal types red is attenuated most, while in 7C/9C dissolved matter makes blue the worst
# channel and green transmits best. The values are rounded readings of those curves, scaled to the
# short (1-8 m) ranges of the scenes; beta_B is set a little apart from beta_D because backscatter
# integrates over a different effective spectrum (Akkaynak & Treibitz 2018).
# `forward_scatter` is the blur sigma, as a fraction of the image width, reached at 1 m range;
# `snow` is marine-snow particles per megapixel (turbidity is mostly fine sediment, which the
# camera sees as haze — the backscatter — so discrete flakes grow only slowly with it); `caustics` scales the light patterns on the floor
# (turbid water diffuses sunlight, so they fade); `kd_down` colours the ambient light at depth.
#
# What each level means physically (green channel; "visibility" is the black-target sighting
# range 4.8 / beta of Davies-Colley, Limnology & Oceanography 33(4), 1988; "at 1.5 m" is the
# direct light left at the aerial survey altitude of the presets):
#   clear  1C  beta_G 0.13 /m  visibility ~37 m  at 1.5 m 82 %   clear coastal water, calm day
#   T1     3C  beta_G 0.30 /m  visibility ~16 m  at 1.5 m 64 %   good coastal visibility
#   T2     5C  beta_G 0.55 /m  visibility  ~9 m  at 1.5 m 44 %   typical harbour or bay
#   T2.5   6C  beta_G 0.67 /m  visibility  ~7 m  at 1.5 m 37 %
#   T3     7C  beta_G 0.80 /m  visibility  ~6 m  at 1.5 m 30 %   turbid, after a swell
#   T3.5   8C  beta_G 1.08 /m  visibility  ~4 m  at 1.5 m 20 %
#   T4     9C  beta_G 1.40 /m  visibility  ~3 m  at 1.5 m 12 %   very turbid, stirred-up silt
# Jerlov's coastal classes are 1C..9C; T2.5 and T3.5 are the even types 6C and 8C between the
# original five, every coefficient the mean of its neighbours' (Solonenko & Mobley tabulate all
# nine types, and their curves interpolate smoothly). They exist because survey registration falls
# within one odd type step once the direct light at survey range drops below about a third.
TURBIDITY = {
    "clear": {"jerlov": "1C", "beta_D": (0.40, 0.13, 0.16), "beta_B": (0.36, 0.12, 0.15),
              "B_inf": (0.04, 0.20, 0.27), "forward_scatter": 0.0006, "snow": 40,
              "caustics": 1.0, "kd_down": (0.38, 0.10, 0.13)},
    "T1": {"jerlov": "3C", "beta_D": (0.55, 0.30, 0.40), "beta_B": (0.50, 0.27, 0.36),
           "B_inf": (0.06, 0.22, 0.24), "forward_scatter": 0.0012, "snow": 120,
           "caustics": 0.7, "kd_down": (0.45, 0.20, 0.28)},
    "T2": {"jerlov": "5C", "beta_D": (0.80, 0.55, 0.75), "beta_B": (0.72, 0.50, 0.68),
           "B_inf": (0.09, 0.24, 0.21), "forward_scatter": 0.0022, "snow": 250,
           "caustics": 0.45, "kd_down": (0.55, 0.32, 0.48)},
    "T2.5": {"jerlov": "6C", "beta_D": (0.92, 0.67, 1.00), "beta_B": (0.83, 0.62, 0.91),
             "B_inf": (0.105, 0.245, 0.19), "forward_scatter": 0.0027, "snow": 300,
             "caustics": 0.35, "kd_down": (0.62, 0.41, 0.64)},
    "T3": {"jerlov": "7C", "beta_D": (1.05, 0.80, 1.25), "beta_B": (0.95, 0.74, 1.15),
           "B_inf": (0.12, 0.25, 0.17), "forward_scatter": 0.0032, "snow": 350,
           "caustics": 0.25, "kd_down": (0.70, 0.50, 0.80)},
    "T3.5": {"jerlov": "8C", "beta_D": (1.35, 1.08, 1.65), "beta_B": (1.23, 1.00, 1.53),
             "B_inf": (0.135, 0.255, 0.155), "forward_scatter": 0.0048, "snow": 400,
             "caustics": 0.17, "kd_down": (0.80, 0.61, 1.01)},
    "T4": {"jerlov": "9C", "beta_D": (1.70, 1.40, 2.10), "beta_B": (1.55, 1.30, 1.95),
           "B_inf": (0.15, 0.26, 0.14), "forward_scatter": 0.0070, "snow": 450,
           "caustics": 0.1, "kd_down": (0.90, 0.72, 1.25)},
}

# Two cameras, so that sets can differ in intrinsics as in the reference study. `focal` is the focal
# length in pixels as a multiple of the image width; `principal` offsets the principal point from
# the image centre, as fractions of width and height.
CAMERAS = {
    "A": {"focal": 0.90, "principal": (0.0, 0.0)},
    "B": {"focal": 0.72, "principal": (0.012, -0.009)},
}

# Parameters every set has; a preset overrides some, the user's spec overrides the rest.
DEFAULTS = {
    "layout": "aerial", "images": 20, "size": (1024, 768), "turbidity": "clear", "seed": 0,
    "camera": "A", "focal": None,
    "area": (0.0, 0.0),          # centre (x, y) in metres of the region the cameras survey
    "altitude": 1.5,             # m above the floor: aerial and close_range
    "overlap": 0.75,             # forward overlap between neighbouring images
    "side_overlap": 0.6,         # between aerial strips
    "strips": 2,                 # aerial strips (lawn-mower legs)
    "distance": 1.3,             # m from the wall: oblique_wall; arc radius: far_oblique
    "pitch": 35.0,               # degrees below horizontal: oblique_wall
    "wall": "north_inner",       # which wall face the oblique pass follows
    "arc": 60.0,                 # degrees of arc covered by far_oblique cameras
    "sand_cover": 0.25,          # fraction of the mosaic floor hidden by sand
    "algae": 0.15,               # fraction of surfaces with algae
    "blocks": 24,                # loose blocks and bricks on the floor
    "water_depth": 5.0,          # m from the surface to the floor: colours the ambient light
    "caustics": 0.3,             # strength of caustics in clear water
    "strobe": 0.0,               # 0 = ambient light only; >0 adds a camera-mounted strobe
    "white_balance": "none",     # "none" (as shot, blue-green) or "corrected" (custom WB)
    "noise": 0.0137,             # sensor noise std at mid-grey, linear units, for a frame 1280 px
                                 # wide (scaled with the width; fitted: scenes.water)
    "jpeg_quality": 90,
}

# The seven sets of the reference study (a survey of submerged Roman rooms), by number:
#   1 aerial_sand      aerial strips over the floor while it was still covered in sand
#   2 aerial_clean     the same area after cleaning: the mosaic floor is visible
#   3 close_range      low-altitude, high-overlap aerial set, good visibility
#   4 wall_camera_b_1  second camera, corrected white balance, oblique pass along the outer north wall
#   5 wall_camera_b_2  second camera, corrected white balance, oblique pass along the outer east wall
#   6 far_oblique      far oblique views of the whole room, open water in the background
#   7 wall_oblique     oblique pass along the inner north wall
# The presets hold the geometry; studies/baiae.yaml adds the water, chosen so that each set's
# untreated images orient what the survey reports: 1-2 aerial strips at 1.5 m in T2 (OR orients
# 39 % of the sandy floor, 76 % of the clean one); 3 at 0.8 m in T1 (98 %); 4-5 camera B at a
# 1.6 m slant range from the outer walls in T1 (43 %, 35 %: in T2 or T3 they oriented almost
# nothing); 6 an arc 5 m out in T1, 4.1 m to its aim point (35 %: in T2 10 % of the direct light
# is left there, and it oriented 0-2 images); 7 at 1.6 m in T2 (none, as in the survey). The
# reasons are beside each set in the study file; scenes/baseline.py turns the calibration into
# the warning of `doe validate`.
PRESETS = {
    "aerial_sand": {"layout": "aerial", "images": 20, "sand_cover": 0.8, "altitude": 1.5},
    "aerial_clean": {"layout": "aerial", "images": 20, "sand_cover": 0.08, "altitude": 1.5},
    "close_range": {"layout": "close_range", "images": 16, "altitude": 0.8, "overlap": 0.85,
                    "area": (-0.6, 0.3), "sand_cover": 0.15},
    "wall_camera_b_1": {"layout": "oblique_wall", "images": 14, "camera": "B",
                        "white_balance": "corrected", "wall": "north_outer"},
    "wall_camera_b_2": {"layout": "oblique_wall", "images": 14, "camera": "B",
                        "white_balance": "corrected", "wall": "east_outer"},
    "far_oblique": {"layout": "far_oblique", "images": 14, "distance": 5.0, "altitude": 2.2,
                    "overlap": 0.85},
    "wall_oblique": {"layout": "oblique_wall", "images": 14, "wall": "north_inner"},
}

WALLS = ("north_inner", "south_inner", "east_inner", "west_inner",
         "north_outer", "south_outer", "east_outer", "west_outer")


class SpecError(DoeError, ValueError):
    """A bad synthetic-set spec: a ValueError for library callers, a DoeError for the CLI."""


def _fail(key: str, message: str, choices=None, word=None) -> None:
    hint = did_you_mean(word, choices) if choices is not None else ""
    raise SpecError(f"{key}: {message}{hint}")


def parse_size(value) -> tuple[int, int]:
    """'640x480', (640, 480) or [640, 480] -> (640, 480)."""
    if isinstance(value, str):
        match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", value)
        if not match:
            _fail("size", f"expected WIDTHxHEIGHT such as 640x480, got {value!r}")
        value = (int(match.group(1)), int(match.group(2)))
    if (not isinstance(value, (tuple, list)) or len(value) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in value)):
        _fail("size", f"expected WIDTHxHEIGHT such as 640x480, got {value!r}")
    width, height = value
    if not (32 <= width <= 8192 and 32 <= height <= 8192):
        _fail("size", f"each side must be between 32 and 8192 pixels, got {width}x{height}")
    return (width, height)


# key -> (kind, constraint). Ranges are what the generator can render sensibly, not physics.
_RULES = {
    "layout": ("choice", LAYOUTS), "turbidity": ("choice", tuple(TURBIDITY)),
    "camera": ("choice", tuple(CAMERAS)), "wall": ("choice", WALLS),
    "white_balance": ("choice", ("none", "corrected")),
    "images": ("int", (2, 500)), "seed": ("int", (0, 2**31 - 1)), "blocks": ("int", (0, 80)),
    "jpeg_quality": ("int", (30, 100)), "strips": ("int", (1, 10)),
    "focal": ("float_or_none", (0.2, 5.0)), "altitude": ("float", (0.3, 5.0)),
    "overlap": ("float", (0.3, 0.95)), "side_overlap": ("float", (0.0, 0.9)),
    "distance": ("float", (0.5, 10.0)), "pitch": ("float", (0.0, 80.0)),
    "arc": ("float", (5.0, 180.0)), "sand_cover": ("float", (0.0, 1.0)),
    "algae": ("float", (0.0, 1.0)), "water_depth": ("float", (0.5, 40.0)),
    "caustics": ("float", (0.0, 1.0)), "strobe": ("float", (0.0, 5.0)),
    "noise": ("float", (0.0, 0.1)), "area": ("pair", (-3.0, 3.0)), "size": ("size", None),
}


def _check_number(key, value, kind, bounds):
    if kind == "float_or_none" and value is None:
        return None
    is_int = isinstance(value, int) and not isinstance(value, bool)
    if kind == "int" and not is_int:
        _fail(key, f"expected an integer, got {value!r}")
    if kind != "int" and not (is_int or isinstance(value, float)):
        _fail(key, f"expected a number, got {value!r}")
    low, high = bounds
    if not low <= value <= high:
        _fail(key, f"must be between {low} and {high}, got {value!r}")
    return int(value) if kind == "int" else float(value)


def _check_value(key, value):
    kind, constraint = _RULES[key]
    if kind == "choice":
        if value not in constraint:
            _fail(key, f"unknown value {value!r}; one of {', '.join(constraint)}", constraint, value)
        return value
    if kind == "size":
        return list(parse_size(value))
    if kind == "pair":
        if not isinstance(value, (list, tuple)) or len(value) != 2:
            _fail(key, f"expected two numbers [x, y] in metres, got {value!r}")
        return [_check_number(key, v, "float", constraint) for v in value]
    return _check_number(key, value, kind, constraint)


# `markers:` (scenes.markers) is optional and has no default: a set without it keeps exactly the
# parameter dict it had before markers existed, and so its fingerprint and every run id.
MARKER_DEFAULTS = {"count": 4, "dictionary": "4x4_50", "size": 0.15, "spread": 0.5}
_MARKER_RULES = {"count": ("int", (1, 50)), "size": ("float", (0.02, 1.0)),
                 "spread": ("float", (0.1, 3.0))}


def _with_defaults(name: str, value, defaults: dict, example: str) -> dict:
    """A mapping parameter (`markers:`, `charuco:`) merged over its defaults; SpecError for
    anything but a mapping, or a key it does not have."""
    if not isinstance(value, dict):
        _fail(name, f"expected a mapping such as {example}, got {value!r}")
    for key in value:
        if key not in defaults:
            _fail(f"{name}.{key}", f"unknown parameter; allowed: {', '.join(defaults)}",
                  defaults, key)
    return {**defaults, **value}


def _check_markers(value) -> dict:
    """{count, dictionary, size (m, the black square's side), spread (m)} with defaults."""
    merged = _with_defaults("markers", value, MARKER_DEFAULTS,
                            "{count: 4, dictionary: 4x4_50, size: 0.15}")
    try:
        name = check_dictionary(merged["dictionary"], "markers.dictionary")
    except DoeError as error:
        raise SpecError(str(error)) from None
    checked = {"dictionary": name, **{key: _check_number(f"markers.{key}", merged[key], *rule)
                                      for key, rule in _MARKER_RULES.items()}}
    available = len(dictionary(name).bytesList)
    if checked["count"] > available:
        _fail("markers.count", f"{name} has {available} markers, asked for {checked['count']}")
    return dict(sorted(checked.items()))


# `charuco:` (scenes.charuco_plate), like `markers:`, is optional and has no default.
# marker None: 3/4 of the square, as --markers charuco:… takes it
CHARUCO_DEFAULTS = {"squares": [5, 7], "square": 0.06, "marker": None,
                    "dictionary": "4x4_50", "spread": 0.3}
_CHARUCO_RULES = {"square": ("float", (0.01, 0.5)), "marker": ("float_or_none", (0.005, 0.5)),
                  "spread": ("float", (0.0, 3.0))}


def _check_charuco(value) -> dict:
    """{squares [cols, rows], square (m), marker (m), dictionary, spread (m)} with defaults;
    the board itself checked (and its marker side filled in) as `doe reconstruct --markers
    charuco:…` checks it."""
    merged = _with_defaults("charuco", value, CHARUCO_DEFAULTS,
                            "{squares: [5, 7], square: 0.06}")
    squares = merged["squares"]
    if not isinstance(squares, (list, tuple)) or len(squares) != 2:
        _fail("charuco.squares", f"expected [columns, rows], got {squares!r}")
    checked = {"squares": [_check_number("charuco.squares", n, "int", (2, 20)) for n in squares],
               **{key: _check_number(f"charuco.{key}", merged[key], *rule)
                  for key, rule in _CHARUCO_RULES.items()}}
    cols, rows = checked["squares"]
    marker = "" if checked["marker"] is None else f"{checked['marker']}m"
    try:
        board = parse_board(f"charuco:{cols}x{rows}:{checked['square']}m:{marker}:"
                            f"{merged['dictionary']}", "charuco")
    except DoeError as error:
        raise SpecError(str(error)) from None
    return dict(sorted({**checked, "marker": board.marker,
                        "dictionary": board.dictionary}.items()))


def validate_spec(spec: dict) -> dict:
    """The full parameter dict of a synthetic set: DEFAULTS, then the preset, then `spec`.

    `spec` holds the keys of DEFAULTS plus an optional `preset`, `markers` and `charuco`.
    Raises SpecError (a ValueError) naming the bad key, e.g. "turbidity: unknown value 'T5';
    one of clear, T1, ... (did you mean 'T4'?)".
    """
    if not isinstance(spec, dict):
        raise SpecError(f"synthetic: expected a mapping of parameters, got {type(spec).__name__}")
    spec = {k: v for k, v in spec.items() if v is not None or k == "focal"}
    allowed = ("preset", *DEFAULTS, "markers", "charuco")
    for key in spec:
        if key not in allowed:
            _fail(str(key), f"unknown parameter; allowed: {', '.join(allowed)}", allowed, key)
    params = copy.deepcopy(DEFAULTS)
    preset = spec.get("preset")
    if preset is not None:
        if preset not in PRESETS:
            _fail("preset", f"unknown preset {preset!r}; one of {', '.join(PRESETS)}", PRESETS, preset)
        params.update(PRESETS[preset])
    params.update({k: v for k, v in spec.items() if k != "preset"})
    normalised = {key: _check_value(key, params[key]) for key in DEFAULTS}
    normalised["preset"] = preset
    if "markers" in spec:
        normalised["markers"] = _check_markers(spec["markers"])
    if "charuco" in spec:
        normalised["charuco"] = _check_charuco(spec["charuco"])
    # Lists, not tuples, so that the dict survives a JSON round trip unchanged (it is hashed).
    return dict(sorted(normalised.items()))
