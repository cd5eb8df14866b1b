"""Factor levels: what each form of a level in the study file means, per factor role.

    EN:  [OR, HIST, {ACE: {alpha: 8}}, {ACE5: {method: ACE, alpha: 5}}]
    PYR: [1, 2, 3]
    CH:  [RGB, R, G, B]
    SET: [s1, s2]                      (names of `sets`)
    FUSION: [SHARPEST, PYRAMID, {PYR3: {method: PYRAMID, levels: 3}}]   (stack sets only)
    RAW: [camera, greycard, {lin: {wb: camera, gamma: linear, demosaic: DHT}}]  (RAW sets only;
         a level is named after its white balance unless it gives `wb:`)
    CH:  [RGB, G, G_raw]               (G_raw: a RAW set's green photosites, half resolution)
    FRAMES: [{every2: {every: 2}}, {sharp: {count: 20, select: sharp}}]  (video sets only; a
         level is a `frames:` selection, which replaces the set's own)
    TECH: [PASSIVE, ACTIVE, {SGBM9: {technique: PASSIVE, block: 9}}]   (stereo sets only)
    CLAY: [air, 0, 5, 10, 15, 20]       (synthetic stereo sets: clay in the water in mg/l, or
         the rig out of the water; a level overrides the set's `clay`)
    any other factor: {lo: {sfm: {...}}, hi: {sfm: {...}}}  or levels carrying `enhance:`
    (method parameters) or `synthetic:` (overrides of a synthetic set, e.g. turbidity).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import ValidationError

from . import registry
from .errors import did_you_mean
from .raw_files import RAW_CHANNELS
from .schema import FramesSpec
from .validation import first_error
from .video import VideoError, normalise_selection

ROLES = ("EN", "PYR", "CH", "SET", "FUSION", "RAW", "FRAMES", "TECH", "CLAY")
# factors the selection never chooses but blocks on: the image set, and the water of a stereo
# tank (a condition the rig meets, not a setting); `selection: {per: F}` takes one of them
BLOCK_ROLES = ("SET", "CLAY")
OTHER_LEVEL_KEYS = ("sfm", "enhance", "synthetic", "description")


class LevelError(ValueError):
    """A bad level; `path` is relative to the factor's `levels` key."""

    def __init__(self, path: tuple, message: str):
        self.path = path
        super().__init__(message)


@dataclass(frozen=True)
class Level:
    name: str
    value: Any
    params: dict = field(default_factory=dict)
    sfm: dict = field(default_factory=dict)
    enhance: dict = field(default_factory=dict)
    synthetic: dict = field(default_factory=dict)
    method_only: str | None = None  # `enhance` applies only to runs of this method


@dataclass(frozen=True)
class Factor:
    name: str
    role: str  # EN, PYR, CH, SET or other
    levels: tuple[Level, ...]
    range: tuple[float, float] | None = None  # a continuous factor's [low, high]

    @property
    def is_continuous(self) -> bool:
        return self.range is not None

    def coded(self, level_name: str) -> float:
        """A continuous factor's level in coded units: low -> -1, high -> +1."""
        low, high = self.range
        return (2 * float(level_name) - low - high) / (high - low)

    def level(self, name: str) -> Level:
        return next(level for level in self.levels if level.name == name)

    @property
    def level_names(self) -> list[str]:
        return [level.name for level in self.levels]


def split_levels(raw) -> list[tuple[tuple, str, Any]]:
    """Normalise the list and mapping forms into (path, name, settings) triples."""
    if isinstance(raw, dict):
        return [((name,), str(name), settings) for name, settings in raw.items()]
    if not raw:
        raise LevelError((), "a factor needs at least one level")
    items = []
    for index, item in enumerate(raw):
        if isinstance(item, dict):
            if len(item) != 1:
                raise LevelError((index,), "a level written as a mapping has one key, its name "
                                 "(e.g. {ACE: {alpha: 8}})")
            (name, settings), = item.items()
            items.append(((index,), str(name), settings))
        else:
            items.append(((index,), str(item), None))
    return items


def parse_levels(role: str, raw, *, set_names) -> tuple[Level, ...]:
    parse = {"EN": _enhancement_level, "FUSION": _fusion_level, "RAW": _raw_level,
             "FRAMES": _frames_level, "TECH": _technique_level, "CLAY": _clay_level,
             "PYR": _pyramid_level, "CH": _channel_level,
             "SET": lambda p, n, s: _set_level(p, n, s, set_names)}.get(role, _other_level)
    levels, seen, values = [], set(), {}
    for path, name, settings in split_levels(raw):
        if name in seen:
            raise LevelError(path, f"duplicate level {name!r}")
        seen.add(name)
        level = parse(path, name, settings)
        if role == "CLAY" and level.value in values:   # 5 and 5.0: one water, one run id
            raise LevelError(path, f"{name!r} is the same water as {values[level.value]!r}")
        values[level.value] = name
        levels.append(level)
    return tuple(levels)


def _enhancement_level(path, name, settings) -> Level:
    return _method_level(path, name, settings, registry.methods())


def _fusion_level(path, name, settings) -> Level:
    return _method_level(path, name, settings, registry.fusions())


def _raw_level(path, name, settings) -> Level:
    """A RAW development: its white balance is the level's name (`camera`, `greycard`, …)
    unless the level gives `wb:`, so a misspelt name is an error, not a silent default."""
    developer = registry.raw_developer()
    params = dict(settings or {}) if isinstance(settings, dict) or settings is None else None
    if params is None:
        raise LevelError(path, f"parameters of {name!r} must be a mapping, e.g. {{wb: camera}}")
    if "wb" not in params:
        modes = developer.white_balances
        if name not in modes:
            raise LevelError(path, f"unknown white balance {name!r}{did_you_mean(name, modes)}: "
                             f"name a level after one ({', '.join(modes)}) or give it `wb:`")
        params["wb"] = name
    check_method_params(developer, params, path)
    return Level(name=name, value=developer.name, params=params)


def _frames_level(path, name, settings) -> Level:
    """A frame selection of video sets, written as a set's `frames:` and checked by the same
    schema; its normalised form is the level's parameters (the level's name is a label only,
    so two spellings of one selection are one level's worth of runs)."""
    if not isinstance(settings, dict) or not settings:
        raise LevelError(path, f"a FRAMES level gives its frame selection, e.g. "
                         f"{{{name}: {{every: 2}}}} or {{{name}: {{count: 20, select: sharp}}}}")
    try:
        selection = normalise_selection(FramesSpec.model_validate(settings).model_dump())
    except ValidationError as error:
        key_path, message = first_error(error, settings, FramesSpec)
        raise LevelError(path + key_path, message) from None
    except VideoError as error:
        raise LevelError(path + tuple(error.key.split(".")[1:]), str(error)) from None
    return Level(name=name, value="FRAMES", params=selection)


def _technique_level(path, name, settings) -> Level:
    return _method_level(path, name, settings, registry.techniques(), key="technique")


def _clay_level(path, name, settings) -> Level:
    """Clay in the water in mg/l (a number ≥ 0), or `air`: the override of a synthetic stereo
    set's `clay` (the set's generator checks it with the set)."""
    if settings is not None:
        raise LevelError(path, f"a CLAY level is mg/l or air, not a mapping ({name!r})")
    if name.lower() == "air":
        return Level(name="air", value="air", synthetic={"clay": "air"})
    try:
        value = float(name)
    except ValueError:
        value = -1.0
    if not 0 <= value < float("inf"):
        raise LevelError(path, f"a CLAY level is clay in mg/l (≥ 0) or air, got {name!r}")
    return Level(name=name, value=value, synthetic={"clay": value})


def _method_level(path, name, settings, methods, key: str = "method") -> Level:
    """A level naming a method of `methods` (its name, or `method:`) with its parameters."""
    params = dict(settings or {}) if isinstance(settings, dict) or settings is None else None
    if params is None:
        raise LevelError(path, f"parameters of {name!r} must be a mapping, e.g. {{alpha: 8}}")
    method = str(params.pop(key, name))
    if method not in methods:
        raise LevelError(path, f"unknown {key} {method!r}{did_you_mean(method, methods)}"
                         f" (known: {', '.join(methods)})")
    check_method_params(methods[method], params, path)
    return Level(name=name, value=method, params=params)


def check_method_params(method, params: dict, path: tuple) -> None:
    """Names and values of a level's method parameters, checked by the method itself."""
    try:
        method.validate(params)
    except ValueError as error:
        key, _, message = str(error).partition(": ")
        if key in params:
            raise LevelError(path + (key,), message) from None
        raise LevelError(path, str(error)) from None


def _pyramid_level(path, name, settings) -> Level:
    if settings is not None or not name.isdigit():
        raise LevelError(path, f"pyramid level must be an integer ≥ 0, got {name!r}")
    return Level(name=str(int(name)), value=int(name))


def _channel_level(path, name, settings) -> Level:
    channels = registry.channels() + RAW_CHANNELS
    if settings is not None or name not in channels:
        raise LevelError(path, f"unknown channel {name!r}{did_you_mean(name, channels)}"
                         f" (choose from {', '.join(channels)})")
    return Level(name=name, value=name)


def _set_level(path, name, settings, set_names) -> Level:
    if settings is not None:
        raise LevelError(path, "SET levels are names of `sets`; define the set under `sets`")
    if name not in set_names:
        raise LevelError(path, f"unknown image set {name!r}{did_you_mean(name, set_names)}"
                         f" (sets: {', '.join(set_names)})")
    return Level(name=name, value=name)


def _other_level(path, name, settings) -> Level:
    settings = settings or {}
    if not isinstance(settings, dict):
        raise LevelError(path, f"settings of level {name!r} must be a mapping")
    for key in settings:
        if key not in OTHER_LEVEL_KEYS:
            raise LevelError(path + (key,), f"unknown level setting {key!r}"
                             f"{did_you_mean(key, OTHER_LEVEL_KEYS)}"
                             f" (allowed: {', '.join(OTHER_LEVEL_KEYS[:3])})")
    return Level(name=name, value=name, sfm=dict(settings.get("sfm") or {}),
                 enhance=dict(settings.get("enhance") or {}),
                 synthetic=dict(settings.get("synthetic") or {}))


def as_level_list(value: Any) -> list[str]:
    """A constraint or filter value (one level or a list) as a list of level names."""
    return [str(v) for v in (value if isinstance(value, list) else [value])]


def check_range(low: float, high: float) -> None:
    """A continuous factor's range must run upwards (LevelError otherwise)."""
    if not low < high:
        raise LevelError((), f"a range needs low < high, got [{low:g}, {high:g}]")


def level_value(value: float) -> float:
    """A continuous level's value as the study uses it: six significant digits, so that its
    name (``%g``) reads back as the same number."""
    return float(f"{value:.6g}")


def continuous_levels(low: float, high: float, steps: int, *, sfm: str | None = None,
                      param: str | None = None, method: str | None = None) -> tuple[Level, ...]:
    """`steps` equally spaced values from low to high, each a level named by its value (``%g``)
    that sets the SfM option at dotted path `sfm` or the parameter `param` of `method`."""
    check_range(low, high)
    return levels_at(np.linspace(low, high, steps), sfm=sfm, param=param, method=method)


def levels_at(values, *, sfm: str | None = None, param: str | None = None,
              method: str | None = None) -> tuple[Level, ...]:
    """One level per value (in the given order, rounded by `level_value`) that sets the SfM
    option at dotted path `sfm` or the parameter `param` of `method`."""
    levels = []
    for value in values:
        value = level_value(value)
        if sfm is not None:
            nested: dict = value
            for part in reversed(sfm.split(".")):
                nested = {part: nested}
            levels.append(Level(name=f"{value:g}", value=value, sfm=nested))
        else:
            levels.append(Level(name=f"{value:g}", value=value, enhance={param: value},
                                method_only=method))
    return tuple(levels)
