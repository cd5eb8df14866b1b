"""The stereo techniques a study's TECH factor names, with the parameters a level may set.

    TECH: [PASSIVE, {ACTIVE: {threshold: 0.01}}, {SGBM9: {technique: PASSIVE, block: 9}}]

A technique follows the registry's method contract (doe.core.registry): `name`, `version` (part
of every run id: bump it when the same parameters give another cloud), `resolve(params)` (the
defaults overlaid) and `validate(params)` (ValueError naming the parameter first). The colour
channel and the pyramid level are not technique parameters: the study's CH and PYR factors set
them for every technique alike, so the two techniques answer the same question per level.
`run(left, right, rect, projector_columns, parameters)` runs it on a loaded capture: the
passive pair, or each camera's pattern sequence.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Callable

import numpy as np

from doe.core.errors import check_parameter_names

from .active import ActiveParams, active_cloud
from .passive import PassiveParams, passive_cloud
from .rig import Rectification

# the CH level names the techniques take, as stereo.images.grey's channel (None: luminance)
CHANNELS = {"RGB": None, "R": "R", "G": "G", "B": "B"}
# set by the study's CH and PYR factors, never by a TECH level
FROM_FACTORS = ("channel", "level")


@dataclass(frozen=True)
class Technique:
    name: str
    version: str
    params_type: type
    run: Callable[..., np.ndarray]
    needs: str                 # "passive": the image pair; "active": the pattern sequences
    summary: str = ""

    def defaults(self) -> dict[str, Any]:
        return {f.name: _plain(f.default) for f in fields(self.params_type)
                if f.name not in FROM_FACTORS}

    def resolve(self, params: dict[str, Any] | None) -> dict[str, Any]:
        return {**self.defaults(), **(params or {})}

    def validate(self, params: dict[str, Any] | None) -> None:
        check_parameter_names(self.name, params, self.defaults())
        self.parameters(params)

    def parameters(self, params: dict[str, Any] | None, channel: str = "RGB", level: int = 0):
        """The technique's parameter object for a run (ValueError naming a bad value)."""
        values = self.resolve(params)
        if "depth_range_m" in values:
            values["depth_range_m"] = tuple(values["depth_range_m"])
        if channel not in CHANNELS:
            raise ValueError(f"channel: {channel!r}; stereo matches in "
                             f"{', '.join(CHANNELS)}")
        extra = {"channel": CHANNELS[channel]}
        if self.takes_level:
            extra["level"] = level
        return self.params_type(**values, **extra)

    @property
    def takes_level(self) -> bool:
        """True when PYR sets the technique's matching level (passive); active decoding
        works at the images' own resolution, so the study runs it at one PYR level only."""
        return "level" in {f.name for f in fields(self.params_type)}


def _plain(value):
    return list(value) if isinstance(value, tuple) else value


def _passive(left, right, rect: Rectification, columns: int, params: PassiveParams):
    return passive_cloud(left, right, rect, params)


def _active(left, right, rect: Rectification, columns: int, params: ActiveParams):
    return active_cloud(left, right, rect, columns, params)


TECHNIQUES: dict[str, Technique] = {
    "PASSIVE": Technique("PASSIVE", "1", PassiveParams, _passive, "passive",
                         "semi-global block matching on the rectified pair, refined to "
                         "sub-pixel disparities"),
    "ACTIVE": Technique("ACTIVE", "1", ActiveParams, _active, "active",
                        "gray-code structured light: stripe edges decoded per camera, "
                        "matched by code"),
}

