"""Write a synthetic image set: JPEG images with EXIF focal length, a COLMAP ground-truth model
and scene.json (with markers, their true corners there and their centres in markers.csv, and a
ChArUco board's true corners by id); plus the montage of every preset in every water type."""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import cv2
import numpy as np

from doe.core.errors import DoeError
from doe.core.images import write_image

from . import colmap_io, exif, layouts, render, water
from .presets import PRESETS, TURBIDITY, validate_spec
from .scene import scene_for

# Bump whenever the bytes written for the same parameters change; it is part of every run id.
GENERATOR_VERSION = "5"


_scene_for = scene_for   # the name tests/scenes reach it by


def frame_linear(scene, params: dict, K, pose, index: int) -> np.ndarray:
    """Frame `index` (H, W, 3) float32 in linear light, after the water and the particles,
    before the sensor."""
    R, t = pose
    coeffs = TURBIDITY[params["turbidity"]]
    rng = np.random.default_rng([params["seed"], 11, index])
    K_cv = render.opencv_intrinsics(K)
    view = render.render_view(scene, K, R, t, params["size"])
    rays = water.pixel_rays(K_cv, params["size"])
    J, ranges = water.radiance(view, scene, rays, R, t, params, coeffs, rng)
    image = water.through_water(J, ranges, rays, R, params, coeffs)
    image = water.forward_scatter(image, ranges, coeffs)
    return water.interleaved(water.marine_snow(image, ranges, K[0, 0], params, coeffs, rng))


def _encode(srgb: np.ndarray, params: dict, K) -> bytes:
    ok, data = cv2.imencode(".jpg", cv2.cvtColor(srgb, cv2.COLOR_RGB2BGR),
                            [cv2.IMWRITE_JPEG_QUALITY, params["jpeg_quality"]])
    if not ok:
        raise DoeError("could not encode a JPEG image")
    width, height = params["size"]
    segment = exif.exif_segment(K[0, 0], width, height, f"synthetic camera {params['camera']}")
    return exif.with_exif(data.tobytes(), segment)


class _Set:
    """One set's scene, camera and poses, and the white balance fixed on its first frame."""

    def __init__(self, params: dict):
        self.params, self.scene = params, _scene_for(params)
        self.K = layouts.intrinsics(params)
        self.poses = layouts.camera_poses(params, self.K)
        self.gains = None
        if params["white_balance"] == "corrected":
            self.gains = water.grey_world_gains(self.linear(0))

    def linear(self, index: int) -> np.ndarray:
        return frame_linear(self.scene, self.params, self.K, self.poses[index], index)

    def ranges(self, index: int) -> np.ndarray:
        """Range (H, W) float32 in metres from the camera to what each pixel sees (inf: open water)."""
        R, t = self.poses[index]
        view = render.render_view(self.scene, self.K, R, t, self.params["size"])
        return water.surface_ranges(view, water.pixel_rays(render.opencv_intrinsics(self.K),
                                                           self.params["size"]))

    def image(self, index: int) -> np.ndarray:
        """Frame `index` as uint8 sRGB (H, W, 3), RGB order."""
        rng = np.random.default_rng([self.params["seed"], 13, index])
        return water.expose(self.linear(index), self.params, rng, self.gains)[0]


def _describe(params: dict, the_set: _Set, names: list) -> dict:
    low, high = (np.asarray(v, float) for v in the_set.scene.extent)
    centres = np.array([-R.T @ t for R, t in the_set.poses])
    width, height = params["size"]
    K = the_set.K
    return {
        "generator_version": GENERATOR_VERSION,
        "seed": params["seed"],
        "params": params,
        "water": TURBIDITY[params["turbidity"]],
        "extent": {"min": low.round(6).tolist(), "max": high.round(6).tolist(),
                   "diagonal_m": round(float(np.linalg.norm(high - low)), 6)},
        "cameras_extent_m": round(float(np.linalg.norm(np.ptp(centres, axis=0))), 6),
        "camera": {"model": "PINHOLE", "width": width, "height": height,
                   "params": [round(float(v), 9) for v in (K[0, 0], K[1, 1], K[0, 2], K[1, 2])]},
        "images": names,
        **({"markers": _marker_truth(the_set.scene)} if the_set.scene.markers else {}),
        **({"charuco": {str(i): np.round(c, 9).tolist() for i, c in the_set.scene.board.items()}}
           if the_set.scene.board else {}),
    }


def _marker_truth(scene) -> dict:
    """id → the marker's 4 true world corners (OpenCV's order), for scene.json."""
    return {str(i): np.round(c, 9).tolist() for i, c in sorted(scene.markers.items())}


def _control_csv(scene) -> str:
    """The markers' true centres as a ground-control file (`doe reconstruct --gcp`)."""
    rows = [f"{i},{x:.6f},{y:.6f},{z:.6f}" for i, (x, y, z) in
            ((i, c.mean(0)) for i, c in sorted(scene.markers.items()))]
    return "id,x,y,z\n" + "\n".join(rows) + "\n"


def is_complete(out_dir: Path, params: dict) -> bool:
    """True when out_dir holds a finished set made from exactly these parameters."""
    try:
        done = json.loads((Path(out_dir) / "scene.json").read_text())
    except (OSError, ValueError):
        return False
    return done.get("generator_version") == GENERATOR_VERSION and done.get("params") == params


def _write_set(folder: Path, params: dict) -> None:
    the_set = _Set(params)
    (folder / "images").mkdir(parents=True)
    names = [f"img_{i:03d}.jpg" for i in range(params["images"])]
    for index, name in enumerate(names):
        (folder / "images" / name).write_bytes(_encode(the_set.image(index), params, the_set.K))
    colmap_io.write_model(folder / "ground_truth", the_set.K, params["size"], the_set.poses, names)
    if the_set.scene.markers:
        (folder / "markers.csv").write_text(_control_csv(the_set.scene))
    # scene.json goes last: its presence marks the set complete.
    text = json.dumps(_describe(params, the_set, names), indent=1, sort_keys=True)
    (folder / "scene.json").write_text(text + "\n")


def _replace(target: Path, finished: Path, params: dict) -> None:
    """Move a finished set into place; an older set there is replaced, anything else is kept.
    If another process finished the same set meanwhile, its copy stays and ours goes."""
    if is_complete(target, params):
        shutil.rmtree(finished)
        return
    if target.exists():
        if (target / "scene.json").exists() or (target.is_dir() and not any(target.iterdir())):
            shutil.rmtree(target)
        else:
            shutil.rmtree(finished)
            raise DoeError(f"{target} exists and is not a synthetic image set; "
                           "choose another folder")
    os.replace(finished, target)


def generate_set(out_dir, *, preset=None, layout=None, images=None, size=None,
                 turbidity="clear", seed=0, **overrides) -> Path:
    """Generate a synthetic set into out_dir (skipped when it is already there) and return it.

    Writes out_dir/images/*.jpg (focal length in EXIF), out_dir/ground_truth/ (COLMAP text
    model, cam_from_world poses) and out_dir/scene.json. The set is built in a sibling folder
    and renamed into place, so an interrupted run never leaves a folder that looks complete.
    Raises SpecError (a ValueError and a DoeError) for bad parameters."""
    spec = {"preset": preset, "layout": layout, "images": images, "size": size,
            "turbidity": turbidity, "seed": seed, **overrides}
    params = validate_spec(spec)
    out_dir = Path(out_dir)
    if is_complete(out_dir, params):
        return out_dir
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    partial = out_dir.with_name(f".{out_dir.name}.partial-{os.getpid()}")
    shutil.rmtree(partial, ignore_errors=True)
    try:
        _write_set(partial, params)
    except BaseException:
        shutil.rmtree(partial, ignore_errors=True)
        raise
    _replace(out_dir, partial, params)
    return out_dir


def montage(path, *, size=(320, 240), seed: int = 0) -> Path:
    """One image per preset (rows) and turbidity level (columns), labelled, as a PNG."""
    rows = []
    for name in PRESETS:
        tiles = []
        for level in TURBIDITY:
            params = validate_spec({"preset": name, "turbidity": level, "seed": seed,
                                    "size": list(size)})
            the_set = _Set(params)
            tile = the_set.image(params["images"] // 2).copy()
            cv2.putText(tile, f"{name} {level}", (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                        (255, 255, 255), 1, cv2.LINE_AA)
            tiles.append(tile)
        rows.append(np.hstack(tiles))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_image(path, np.vstack(rows))
