"""Checkerboard views to calibrate the tank rig with, in air or in water, through its ports.

`doe synth OUT --preset tank_calibration --clay air|MG_L [--port flat|dome]` writes them:
OUT/left/view_00.png…, OUT/right/ (the same names: taken together) and OUT/truth.json, ready
for `doe calibrate OUT --board 11x8 --square 25mm --stereo left right`.

The cameras are the tank rig's as built (scenes.tank_rig.build_rig: image size, focal length
in air, baseline, convergence), each a lens without distortion behind the spec's port, and the
views are traced through the port ray by ray (scenes.housing) — the refraction itself, not the
paraxial focal length tank_rig.effective_focal gives the tank's renderer. The clay's turbidity
is not rendered: the board is a calibration target seen in clear water, and only the water's
refractive index changes the geometry.

truth.json is scenes.checkerboard's (camera_matrix: the lens in air; rig: R, T, baseline_m)
with the housing's (scenes.housing.HousedCamera.truth: the port, its glass, the medium's index
and the paraxial camera matrix in the medium).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checkerboard import Board, CameraTruth, ViewSet, write_checkerboard_set
from .housing import N_AIR, PORTS, HousedCamera
from .tank_rig import RigSpec, build_rig
from .tank_water import N_WATER

PRESET = "tank_calibration"
# 0.30 × 0.225 m of squares: in both images of the 36° rig near its crossing at about 1 m,
# behind a flat port in water too (its field is n times narrower), with squares of about
# 24 px at 640 px wide in air (the reference's 8 mm squares would be 7 px there). 88 corners
# rather than a 9x6 board's 54: the principal point of this long lens (a 37° field) came out
# up to 0.5 % off with 54 corners over four seeds, up to 0.4 % with 88
BOARD = Board(inner_corners=(11, 8), square_m=0.025)
VIEWS = 12


@dataclass(frozen=True)
class RigPair:
    """The right camera relative to the left (X_right = R · X_left + T), as
    scenes.checkerboard.Rig gives it."""

    rotation: np.ndarray
    translation: np.ndarray

    @property
    def baseline_m(self) -> float:
        return float(np.linalg.norm(self.translation))

    def extrinsics(self) -> tuple[np.ndarray, np.ndarray]:
        return self.rotation, self.translation


def tank_cameras(spec: RigSpec, in_water: bool) -> tuple[HousedCamera, RigPair]:
    """The rig's camera (the lens in air behind spec.port, in water or air) and its pair."""
    rig = build_rig(spec, in_water=False)   # the lens's own intrinsics: the port is traced
    (focal, _, cx), (_, _, cy), _ = rig.left.K
    lens = CameraTruth(size=tuple(spec.size), focal_px=float(focal),
                       principal_point=(float(cx), float(cy)))
    camera = HousedCamera(lens, PORTS[spec.port], N_WATER if in_water else N_AIR)
    return camera, RigPair(rig.right.R, rig.right.t)


def write_tank_calibration_set(out_dir, spec: RigSpec = RigSpec(), *, in_water: bool,
                               views: int = VIEWS, board: Board = BOARD, seed: int = 0,
                               samples: int = 3) -> ViewSet:
    """Render `views` board poses seen by both cameras into out_dir (see the module)."""
    camera, pair = tank_cameras(spec, in_water)
    return write_checkerboard_set(out_dir, camera=camera, board=board, views=views, rig=pair,
                                  seed=seed, samples=samples)
