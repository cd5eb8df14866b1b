"""A synthetic stereo tank: two cameras and a projector in housings, an object at about 1 m,
water with clay in suspension; the images of both techniques and their exact ground truth.

render_tank(TankSpec) -> TankCapture, deterministic from spec.seed:
- passive: the (left, right) pair under ambient light (and the projector's white when
  `passive_projector`), uint16 BGR, linear (as developed from RAW, which the reference used);
- active: per camera the gray-code sequence (stereo.graycode.column_patterns, in projection
  order), (N, H, W, 3) uint16; `pattern_names` names them;
- rig: the true rig (left camera at the origin; K with the port's effective focal length in
  water, see scenes.tank_rig); depth: per camera z at each pixel centre (NaN off the object);
- surface: the object itself (TankObject: signed_distance of rig points, exact);
- projector_lux: the all-white projector's illuminance on the object per left pixel.
Objects (scenes.tank_objects): plane, cylinder, amphora (textured, for accuracy and density)
and mask (dark and almost textureless: where passive matching fails and active does not).
The truth alone, without the images, comes from the spec: rig_of(spec), tank_surface(spec)
and tank_object_mask(spec) are what render_tank uses (a study's stereo run of a set it did not
render rebuilds them from truth.json via scenes.tank_files.tank_spec_from_truth).
Exposure: one per sequence, shared by both cameras (triggered together with the same
settings), set so the 99.5th percentile of the brighter camera's first frame (the white frame;
the passive image) is EXPOSURE_TARGET of full scale, as an exposure time
from 0.8 to 10 s did in the reference; the noise is then shot noise of a sensor collecting
FULL_WELL electrons at full scale plus read noise READ_NOISE, both times `noise`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stereo.graycode import column_patterns

from .tank_objects import OBJECTS, TankObject, make_object
from .tank_render import (SAMPLES, Geometry, ambient_backscatter, beam_backscatter,
                          beam_samples, depth_map, frame, geometry, pattern_tables,
                          projector_irradiance, shading, to_pixels)
from .tank_rig import Device, Rig, RigSpec, build_rig
from .tank_water import Water, photopic_lux

TANK_PRESETS = {"tank_plane": "plane", "tank_cylinder": "cylinder", "tank_amphora": "amphora",
                "tank_mask": "mask"}
EXPOSURE_TARGET = 0.8
FULL_WELL = 20000.0
READ_NOISE = 0.002


@dataclass(frozen=True)
class TankSpec:
    object: str = "amphora"
    clay_mg_l: float | None = 0.0     # None: the rig in air
    rig: RigSpec = field(default_factory=RigSpec)
    ambient_lux: float = 20.0
    noise: float = 1.0
    passive_projector: bool = False
    active: bool = True               # False: the passive pair only (no pattern sequences)
    samples: int = SAMPLES
    seed: int = 0

    def __post_init__(self):
        if self.object not in OBJECTS:
            raise ValueError(f"object: {self.object!r} is not one of {', '.join(OBJECTS)}")


@dataclass
class TankCapture:
    spec: TankSpec
    rig: Rig
    surface: TankObject
    passive: tuple[np.ndarray, np.ndarray]
    active: tuple[np.ndarray, np.ndarray]
    pattern_names: list[str]
    depth: tuple[np.ndarray, np.ndarray]
    projector_lux: np.ndarray

    @property
    def object_mask(self) -> np.ndarray:
        """Left pixels that see the object."""
        return np.isfinite(self.depth[0])


def tank_spec(preset: str, **overrides) -> TankSpec:
    if preset not in TANK_PRESETS:
        raise ValueError(f"preset: {preset!r} is not one of {', '.join(TANK_PRESETS)}")
    return TankSpec(object=TANK_PRESETS[preset], **overrides)


def rig_of(spec: TankSpec) -> Rig:
    """The true rig of a capture: the port's effective intrinsics in the spec's medium."""
    return build_rig(spec.rig, in_water=not Water(spec.clay_mg_l).is_air)


def tank_surface(spec: TankSpec, painted: bool = True) -> TankObject:
    """The capture's object (shape, pose, texture) without rendering anything; `painted`
    False: its shape and pose only (what measuring a cloud against it needs)."""
    return make_object(spec.object, (0.0, 0.0, rig_of(spec).crossing_m), seed=spec.seed,
                       painted=painted)


def tank_object_mask(spec: TankSpec) -> np.ndarray:
    """The left camera's pixels that see the object (H, W) bool: TankCapture.object_mask,
    from the spec alone (one ray per pixel, no shading)."""
    return np.isfinite(depth_map(rig_of(spec).left, tank_surface(spec)))


def render_tank(spec: TankSpec) -> TankCapture:
    water = Water(spec.clay_mg_l)
    rig = rig_of(spec)
    surface = tank_surface(spec)
    rng = np.random.default_rng(spec.seed + 1)
    patterns = column_patterns(rig.projector.size[0])
    # the sequences need every pattern; the passive pair at most the first (all white), and
    # none when the projector stays off for it
    used = patterns if spec.active else patterns[:1] if spec.passive_projector else []
    tables = [pattern_tables(row, rig.projector, water) for _, row in used]
    shots, geos = [], []
    for camera in (rig.left, rig.right):
        geo = geometry(camera, rig.projector, surface, spec.samples)
        geos.append(geo)
        shots.append(_camera(camera, rig.projector, geo, water, spec, projector_on=bool(tables)))
    passive = _expose([np.stack([shoot(tables[0] if spec.passive_projector else None)])
                       for shoot in shots], spec.noise, rng)
    passive = [frames[0] for frames in passive]
    active = (_expose([np.stack([shoot(t) for t in tables]) for shoot in shots], spec.noise, rng)
              if spec.active else [np.zeros((0,) + camera.size[::-1] + (3,), np.uint16)] * 2)
    lux = photopic_lux(to_pixels(projector_irradiance(geos[0], water), spec.samples))
    depth = tuple(depth_map(camera, surface) for camera in (rig.left, rig.right))
    return TankCapture(spec, rig, surface, tuple(passive), tuple(active),
                       [name for name, _ in patterns], depth, lux)


def _camera(camera: Device, projector: Device, geo: Geometry, water: Water, spec: TankSpec,
            projector_on: bool):
    """A function: pattern tables (None: projector off) → the linear image (H, W, 3).
    `projector_on`: whether any image will have the projector on (else its beam in the water
    is not sampled)."""
    beam = beam_samples(camera, projector, geo, water, spec.samples) if projector_on else None
    veil = ambient_backscatter(geo, water, spec.ambient_lux, spec.samples)
    shade = shading(geo, water, spec.ambient_lux, spec.samples, camera.K[0, 0])

    def shoot(tables):
        return frame(shade, tables) + veil + beam_backscatter(beam, tables)
    return shoot


def _expose(sequences: list[np.ndarray], noise: float, rng) -> list[np.ndarray]:
    """One exposure for the rig's sequences (one (N, H, W, 3) stack of linear frames per
    camera: the cameras are triggered together with the same settings) → uint16 with noise."""
    reference = max(float(np.percentile(frames[0], 99.5)) for frames in sequences)
    gain = np.float32(EXPOSURE_TARGET / max(reference, 1e-12))
    out = []
    for frames in sequences:
        scaled = frames.astype(np.float32) * gain
        sigma = np.sqrt(np.maximum(scaled, 0) / FULL_WELL + READ_NOISE ** 2) * np.float32(noise)
        scaled += sigma * rng.standard_normal(scaled.shape, dtype=np.float32)
        out.append(np.clip(np.rint(scaled * 65535), 0, 65535).astype(np.uint16))
    return out
