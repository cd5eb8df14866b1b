"""One `synthetic:` set source for the three generators: underwater sets, macro focus stacks and
the stereo tank (a tank_* preset: scenes.tank_source).

A study writes ``synthetic: {preset: macro_coin, views: 12, stack: 7}`` exactly like an underwater
set; the macro generator is chosen by a ``macro_*`` preset, and a level's override merged into
an already normalised macro parameter set is recognised by its macro-only `object` key.
"""

from __future__ import annotations

from .generate import GENERATOR_VERSION, generate_set
from .macro import MACRO_GENERATOR_VERSION, MACRO_PRESETS, generate_macro_set, validate_macro_spec
from .presets import validate_spec
from .tank_source import (TANK_GENERATOR_VERSION, generate_tank, is_tank, validate_tank_spec,
                          without_run_keys)


def is_macro(params: dict) -> bool:
    """True for parameters of the macro generator (a macro_* preset, or normalised macro ones)."""
    preset = params.get("preset")
    return (isinstance(preset, str) and preset in MACRO_PRESETS) or "object" in params


def validate_any(spec: dict) -> dict:
    """Normalised parameters of either generator; SpecError naming the key."""
    if isinstance(spec, dict) and is_tank(spec):
        return validate_tank_spec(spec)
    if isinstance(spec, dict) and is_macro(spec):
        return validate_macro_spec(spec)
    return validate_spec(spec)


def generate_any(folder, **params):
    """Generate the set these (normalised) parameters describe into `folder`."""
    if is_tank(params):
        return generate_tank(folder, **params)
    if is_macro(params):
        return generate_macro_set(folder, **params)
    return generate_set(folder, **params)


def version_for(params: dict) -> str:
    """The version of the generator these parameters use (part of the set's fingerprint);
    underwater sets keep the plain generator version, so their fingerprints are unchanged."""
    if is_tank(params):
        return "tank-" + TANK_GENERATOR_VERSION
    return "macro-" + MACRO_GENERATOR_VERSION if is_macro(params) else GENERATOR_VERSION


def holds_stacks(params: dict) -> bool:
    """Macro sets hold one focus stack per view (stacks/<view>/slice_NN.png)."""
    return is_macro(params)


def holds_stereo(params: dict) -> bool:
    """Tank sets hold a stereo rig's capture (passive/, active/, truth.json)."""
    return is_tank(params)


def rendered_params(params: dict) -> dict:
    """What the images depend on: a tank set's all but its `calibration` (scenes.tank_source)."""
    return without_run_keys(params) if is_tank(params) else params
