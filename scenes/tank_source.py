"""The synthetic tank as a study's set: `synthetic: {preset: tank_amphora, clay: 5, size: 320x240}`.

validate_tank_spec(spec) normalises the parameters a study may give (every default filled in,
so two spellings of one capture are one set); generate_tank(folder, **params) renders the
capture and writes it as `doe synth --preset tank_*` does (scenes.tank_files): its truth.json
holds the true rig, which a study's stereo run uses as the set's calibration (what a perfect
calibration in the set's own medium would give).

A CLAY level overrides `clay`: mg/l of clay in the water, or "air" for the rig out of it.
`calibration` says which calibration a stereo run of the set uses: `medium` (the default) the
true rig in the set's own medium, as a calibration through the water gives it; `air` the rig
as calibrated out of the tank and used in the water unchanged — a flat port's focal lengths
then short by the water's index (scenes.tank_rig). It changes no pixel, only the runs.
"""

from __future__ import annotations

from pathlib import Path

from .presets import SpecError, parse_size
from .tank import TANK_PRESETS, render_tank, tank_spec
from .tank_files import write_tank_set
from .tank_rig import RigSpec

TANK_GENERATOR_VERSION = "1"
PORTS = ("flat", "dome")
CALIBRATIONS = ("medium", "air")
RUN_KEYS = ("calibration",)
DEFAULTS = {"clay": 0.0, "size": "320x240", "port": "flat", "seed": 0, "ambient_lux": 20.0,
            "noise": 1.0, "calibration": "medium"}


def is_tank(params: dict) -> bool:
    preset = params.get("preset")
    return isinstance(preset, str) and preset in TANK_PRESETS


def validate_tank_spec(spec: dict) -> dict:
    """The full normalised parameters of a tank set; SpecError naming the key."""
    unknown = sorted(set(spec) - set(DEFAULTS) - {"preset"})
    if unknown:
        raise SpecError(f"{unknown[0]}: a tank set takes {', '.join(['preset', *DEFAULTS])}")
    params = {**DEFAULTS, **{k: v for k, v in spec.items() if v is not None}}
    width, height = parse_size(params["size"])
    for key, choices in (("port", PORTS), ("calibration", CALIBRATIONS)):
        if params[key] not in choices:
            raise SpecError(f"{key}: {params[key]!r} is not one of {', '.join(choices)}")
    for key in ("ambient_lux", "noise"):
        value = params[key]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or value < 0:
            raise SpecError(f"{key}: expected a number ≥ 0, got {value!r}")
        params[key] = float(value)
    if isinstance(params["seed"], bool) or not isinstance(params["seed"], int):
        raise SpecError(f"seed: expected an integer, got {params['seed']!r}")
    return {**params, "clay": _clay(params["clay"]), "size": f"{width}x{height}"}


def without_run_keys(params: dict) -> dict:
    """The parameters the rendered images depend on: `calibration` only says which rig a run
    triangulates with, so both calibrations of one capture share its folder."""
    return {key: value for key, value in params.items() if key not in RUN_KEYS}


def _clay(value):
    if isinstance(value, str) and value.strip().lower() == "air":
        return "air"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value >= 0:
        raise SpecError(f"clay: mg/l of clay (a number ≥ 0) or air, got {value!r}")
    return float(value)


def generate_tank(folder, **params) -> Path:
    """Render the tank set these normalised parameters describe into `folder`."""
    spec = tank_spec(params["preset"], clay_mg_l=None if params["clay"] == "air"
                     else params["clay"],
                     rig=RigSpec(size=parse_size(params["size"]), port=params["port"]),
                     ambient_lux=params["ambient_lux"], noise=params["noise"],
                     seed=params["seed"])
    return write_tank_set(folder, render_tank(spec))
