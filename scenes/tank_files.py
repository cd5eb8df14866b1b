"""Writing a synthetic tank capture to a folder (`doe synth --preset tank_*`).

    passive/left.png, passive/right.png        16-bit BGR, linear (as developed from RAW)
    active/left_00.png … right_NN.png          the gray-code sequence, in projection order
    depth_left.npy, depth_right.npy            z per pixel centre (m), NaN off the object
    truth.json                                 the rig (K, R, t per device, OpenCV; the K are
                                               the port's effective intrinsics in the medium),
                                               the water, the object (shape and pose),
                                               pattern names and projector columns, and the
                                               TankSpec it was rendered from ("spec", the rig's
                                               RigSpec under "rig")
The folder appears complete or not at all; an image that cannot be written is an ImageError.
tank_spec_from_truth(truth) gives the TankSpec back, so the set's true surface and object mask
can be rebuilt without its images (scenes.tank.tank_surface, tank_object_mask).
"""

from __future__ import annotations

import json
from dataclasses import asdict, fields
from pathlib import Path

import numpy as np

from doe.core.atomic import atomic_folder
from doe.core.images import write_image

from .tank import TankCapture, TankSpec
from .tank_rig import RigSpec
from .tank_shapes import Rectangle


def write_tank_set(out_dir, capture: TankCapture) -> Path:
    out_dir = Path(out_dir)
    with atomic_folder(out_dir) as partial:
        for folder in ("passive", "active"):
            (partial / folder).mkdir()
        for side, image in zip(("left", "right"), capture.passive):
            _write_bgr(partial / "passive" / f"{side}.png", image)
        for side, frames in zip(("left", "right"), capture.active):
            for index, frame in enumerate(frames):
                _write_bgr(partial / "active" / f"{side}_{index:02d}.png", frame)
        for side, depth in zip(("left", "right"), capture.depth):
            np.save(partial / f"depth_{side}.npy", depth)
        (partial / "truth.json").write_text(json.dumps(tank_truth(capture), indent=1))
    return out_dir


def _write_bgr(path: Path, image: np.ndarray) -> None:
    # the renderer works in OpenCV's BGR order, the project's writer takes RGB
    write_image(path, np.ascontiguousarray(image[..., ::-1]))


def tank_truth(capture: TankCapture) -> dict:
    rig, surface, spec = capture.rig, capture.surface, capture.spec
    devices = {name: {"K": device.K.tolist(), "R": device.R.tolist(), "t": device.t.tolist(),
                      "size": list(device.size)}
               for name, device in (("left", rig.left), ("right", rig.right),
                                    ("projector", rig.projector))}
    shape = surface.shape
    geometry = ({"rectangle": {"width_m": shape.width, "height_m": shape.height}}
                if isinstance(shape, Rectangle) else
                {"revolution": {"heights_m": list(shape.heights), "radii_m": list(shape.radii)}})
    return {"devices": devices, "port": spec.rig.port,
            "clay_mg_l": spec.clay_mg_l, "medium": "air" if spec.clay_mg_l is None else "water",
            "object": {"name": surface.name, **geometry, "R": surface.R.tolist(),
                       "t": surface.t.tolist(),
                       "frame": "X_rig = R · X_local + t; local y up, z towards the cameras"},
            "patterns": capture.pattern_names, "projector_columns": rig.projector.size[0],
            "spec": asdict(spec)}


def tank_spec_from_truth(truth: dict) -> TankSpec:
    """The TankSpec a truth.json (tank_truth) was written from; ValueError naming what is
    missing or unknown (a set written before the spec held its rig has no "spec.rig")."""
    spec = dict(truth.get("spec") or {})
    _check_keys("spec", spec, TankSpec)
    rig = spec.pop("rig")
    if not isinstance(rig, dict):
        raise ValueError(f"truth.json: spec.rig is {rig!r}, not the rig's fields")
    _check_keys("spec.rig", rig, RigSpec)
    # JSON has no tuples: the image sizes come back as lists
    rig = {key: tuple(value) if isinstance(value, list) else value for key, value in rig.items()}
    return TankSpec(rig=RigSpec(**rig), **spec)


def _check_keys(where: str, values: dict, kind) -> None:
    expected = {field.name for field in fields(kind)}
    for label, names in (("no", expected - set(values)), ("an unknown", set(values) - expected)):
        if names:
            raise ValueError(f"truth.json: {where} has {label} {sorted(names)[0]!r} "
                             f"(a {kind.__name__} has {', '.join(sorted(expected))})")
