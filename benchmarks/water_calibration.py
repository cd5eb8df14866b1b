"""Real underwater frames against the synthetic water, on the statistics SfM depends on.

For the real frames of ../shared/data/subvo-pool (skipped with a message where absent) and for
one synthetic set per turbidity level, prints side by side:

- SIFT keypoints per megapixel and per frame: pycolmap 4.2.1 `extract_features` with default
  `FeatureExtractionOptions` on the CPU — the options a study run uses when its `sfm:` section
  sets none (runners/steps/sfm.py; a run uses one thread, which gives the same keypoints); and
  per megapixel in the bottom third of the frame, which for the real pool frames is the near
  floor (see the noise below: the far tile grid, a few pixels per tile, is where most of their
  keypoints are);
- the fraction of putative matches between neighbouring frames that survive geometric
  verification: `match_sequential` with overlap 1 (frame i with frame i+1 only), default
  matching and verification options, inlier matches / raw matches per pair;
- RMS contrast: the standard deviation of the luminance (sRGB, scaled to [0, 1]);
- contrast fall-off with range. Synthetic: the slope k of ln(local contrast) = a - k z over
  32x32-pixel blocks, local contrast = std/mean of the block's luminance, z the block's median
  range in metres. The real frames have no depth; their proxy is the ratio of the mean local
  contrast in the top third of the frame to the bottom third (the pool camera looks forward over
  the floor, so the top is farther). That ratio is printed for every set, but a nadir (aerial)
  synthetic view has no such range gradient: there it is about 1 whatever the water;
- per-channel mean and spread (standard deviation) in sRGB units 0-255: the colour cast;
- the green/red and blue/red ratios of the channel means: red is absorbed first, so these grow
  with the water path (the only attenuation ratio measurable without depth);
- noise in flat regions: Donoho's median absolute deviation of the finest diagonal wavelet band
  (skimage.restoration.estimate_sigma) on the luminance in 0-255 units, over the whole frame and
  over its bottom third. The median is set by whatever covers most of the frame: where that is
  texture at the pixel scale, the band measures the texture, not the sensor. In the real pool
  frames the far floor's tile grid is a few pixels per tile, and the thirds give about 2.2, 2.7
  and 1.0 (top, middle, bottom), so their whole-frame value is mostly tiles; the bottom third
  (near floor, tiles 20+ px across, flat inside) is the closer bound on their noise. A nadir
  synthetic view has no such gradient, and its thirds agree;

Each value is the mean over frames (over pairs for verification); the real columns add the
minimum and maximum, and a synthetic value inside the real range is marked with '*'.

    python benchmarks/water_calibration.py [--images 6] [--size 1280x720] [--preset aerial_clean]
        [--levels clear,T1,T2,T3,T4] [--seed 1] [--real DIR] [--work DIR]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np
import pycolmap
from skimage.restoration import estimate_sigma

from scenes import TURBIDITY, validate_spec
from scenes.generate import _encode, _Set
from scenes.presets import parse_size

REAL = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "subvo-pool" / "images"
LUMA = np.array([0.2126, 0.7152, 0.0722])
BLOCK = 32


@dataclass
class Column:
    """One image set's statistics: a list of values per statistic (one per frame or pair)."""

    name: str
    values: dict = field(default_factory=dict)

    def add(self, key: str, value: float) -> None:
        self.values.setdefault(key, []).append(float(value))


def luminance(rgb: np.ndarray) -> np.ndarray:
    """uint8 RGB (H, W, 3) -> float64 luminance (H, W) in [0, 1] (Rec. 709 weights on sRGB)."""
    return rgb.astype(np.float64) @ LUMA / 255.0


def _blocks(image: np.ndarray) -> np.ndarray:
    """(H, W) -> (H // BLOCK, W // BLOCK, BLOCK, BLOCK), the frame cut into square blocks."""
    h, w = (s // BLOCK * BLOCK for s in image.shape)
    return image[:h, :w].reshape(h // BLOCK, BLOCK, w // BLOCK, BLOCK).swapaxes(1, 2)


def local_contrast(grey: np.ndarray) -> np.ndarray:
    """std / mean of the luminance in each BLOCKxBLOCK block: (H // BLOCK, W // BLOCK)."""
    blocks = _blocks(grey)
    return blocks.std(axis=(2, 3)) / np.maximum(blocks.mean(axis=(2, 3)), 1e-3)


def bottom_third_start(height: int) -> int:
    """The first pixel row of a frame's bottom third, for the noise and the SIFT rows alike."""
    return height - height // 3


def top_bottom_contrast(grey: np.ndarray) -> float:
    """Mean local contrast of the top third of the frame over that of the bottom third: the range
    proxy for a camera looking forward over a floor (the top is farther); about 1 looking down."""
    local = local_contrast(grey)
    third = max(local.shape[0] // 3, 1)
    return float(local[:third].mean() / max(local[-third:].mean(), 1e-6))


def contrast_decay(grey: np.ndarray, ranges: np.ndarray) -> float:
    """k (1/m) in ln(local contrast) = a - k z, fitted over BLOCKxBLOCK blocks seen at a finite
    range; NaN when fewer than 8 blocks or no spread of range."""
    local = local_contrast(grey)
    z = _blocks(ranges)
    finite = np.isfinite(z).all(axis=(2, 3)) & (local > 0)
    if finite.sum() < 8:
        return float("nan")
    zs = np.median(z[finite], axis=(1, 2))
    if np.ptp(zs) < 0.1:
        return float("nan")
    slope, _ = np.polyfit(zs, np.log(local[finite]), 1)
    return float(-slope)


def frame_statistics(column: Column, rgb: np.ndarray, ranges: np.ndarray | None) -> None:
    """Add one frame's image statistics (everything but SIFT and matching) to `column`."""
    grey = luminance(rgb)
    column.add("RMS contrast", grey.std())
    column.add("contrast top/bottom third", top_bottom_contrast(grey))
    if ranges is not None:
        column.add("contrast decay k (1/m)", contrast_decay(grey, ranges))
    means = rgb.reshape(-1, 3).mean(axis=0)
    spreads = rgb.reshape(-1, 3).std(axis=0)
    for channel, mean, spread in zip("RGB", means, spreads):
        column.add(f"mean {channel}", mean)
        column.add(f"spread {channel}", spread)
    column.add("G/R mean ratio", means[1] / max(means[0], 1e-3))
    column.add("B/R mean ratio", means[2] / max(means[0], 1e-3))
    column.add("noise sigma (0-255)", estimate_sigma(grey * 255.0))
    column.add("noise sigma, bottom third",
               estimate_sigma(grey[bottom_third_start(grey.shape[0]):] * 255.0))


def sift_and_verification(column: Column, image_dir: Path, work: Path, size) -> None:
    """Keypoints per frame and per MP, and the verified share of neighbouring frames' matches."""
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    database = work / "database.db"
    extraction = pycolmap.FeatureExtractionOptions()
    extraction.use_gpu = False   # all cores: each image is still extracted by one thread alone
    pycolmap.extract_features(database, image_dir, camera_mode=pycolmap.CameraMode.SINGLE,
                              extraction_options=extraction, device=pycolmap.Device.cpu)
    pairing = pycolmap.SequentialPairingOptions()
    pairing.overlap, pairing.quadratic_overlap = 1, False
    matching = pycolmap.FeatureMatchingOptions()
    matching.use_gpu = False
    pycolmap.match_sequential(database, matching_options=matching, pairing_options=pairing,
                              device=pycolmap.Device.cpu)
    megapixels = size[0] * size[1] / 1e6
    bottom = bottom_third_start(size[1])
    bottom_megapixels = size[0] * (size[1] - bottom) / 1e6
    with pycolmap.Database.open(database) as db:
        for image in db.read_all_images():
            keypoints = db.num_keypoints_for_image(image.image_id)
            column.add("SIFT keypoints / frame", keypoints)
            column.add("SIFT keypoints / MP", keypoints / megapixels)
            rows = db.read_keypoints(image.image_id)[:, 1]
            column.add("SIFT / MP, bottom third",
                       np.count_nonzero(rows >= bottom) / bottom_megapixels)
        pairs, raw = db.read_num_matches()
        inliers = dict(zip(*db.read_two_view_geometry_num_inliers()))
    for pair, count in zip(pairs, raw):
        column.add("verified share of matches", inliers.get(pair, 0) / count if count else 0.0)


def real_column(folder: Path, images: int, size, work: Path) -> Column:
    """The first `images` real frames (by name), resized to `size` where they differ."""
    column = Column("real")
    names = sorted(p for p in folder.iterdir() if p.suffix.lower() in (".jpg", ".jpeg", ".png"))
    out = work / "real" / "images"
    out.mkdir(parents=True, exist_ok=True)
    for path in names[:images]:
        bgr = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if (bgr.shape[1], bgr.shape[0]) == tuple(size):
            shutil.copyfile(path, out / path.name)   # the camera's own JPEG, not re-encoded
        else:
            bgr = cv2.resize(bgr, tuple(size), interpolation=cv2.INTER_AREA)
            cv2.imwrite(str(out / (path.stem + ".png")), bgr)
        frame_statistics(column, cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), None)
    sift_and_verification(column, out, work / "real" / "sfm", size)
    return column


def synthetic_column(preset: str, level: str, images: int, size, seed: int, work: Path) -> Column:
    """A synthetic set rendered as generate_set would write it (same JPEG bytes), with ranges."""
    column = Column(level)
    the_set = _Set(validate_spec({"preset": preset, "images": images, "size": list(size),
                                  "turbidity": level, "seed": seed}))
    out = work / level / "images"
    out.mkdir(parents=True, exist_ok=True)
    for index in range(images):
        data = _encode(the_set.image(index), the_set.params, the_set.K)
        (out / f"img_{index:03d}.jpg").write_bytes(data)
        rgb = cv2.cvtColor(cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR),
                           cv2.COLOR_BGR2RGB)
        frame_statistics(column, rgb, the_set.ranges(index))
    sift_and_verification(column, out, work / level / "sfm", size)
    return column


def _cell(values, real) -> str:
    finite = [v for v in values if np.isfinite(v)]
    if not finite:
        return "-"
    mean = float(np.mean(finite))
    inside = real is not None and real[0] <= mean <= real[1]
    return f"{mean:.3g}{'*' if inside else ' '}"


def table(real: Column | None, synthetic: list[Column]) -> str:
    """The statistics as rows: real min / mean / max, then each synthetic level's mean."""
    keys = list(dict.fromkeys(k for c in synthetic for k in c.values))
    header = f"{'statistic':<26}{'real min':>10}{'real mean':>11}{'real max':>10}" + "".join(
        f"{c.name:>10}" for c in synthetic)
    lines = [header, "-" * len(header)]
    for key in keys:
        values = real.values.get(key) if real is not None else None
        bounds = (min(values), max(values)) if values else None
        left = (f"{bounds[0]:>10.3g}{np.mean(values):>11.3g}{bounds[1]:>10.3g}" if bounds
                else f"{'-':>10}{'-':>11}{'-':>10}")
        lines.append(f"{key:<26}{left}" + "".join(f"{_cell(c.values.get(key, []), bounds):>10}"
                                                  for c in synthetic))
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=6, help="frames per set (real: the first N)")
    parser.add_argument("--size", default="1280x720", help="WxH of every frame (real: resized)")
    parser.add_argument("--preset", default="aerial_clean")
    parser.add_argument("--levels", default=",".join(TURBIDITY))
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--real", type=Path, default=REAL, help="folder of real frames")
    parser.add_argument("--work", type=Path, help="scratch folder (default: a temp dir)")
    args = parser.parse_args(argv)
    size = parse_size(args.size)
    levels = [level for level in args.levels.split(",") if level]
    unknown = [level for level in levels if level not in TURBIDITY]
    if unknown or args.images < 2:
        print(f"error: --levels: unknown {unknown}" if unknown else "error: --images must be >= 2")
        return 2
    work = args.work or Path(tempfile.mkdtemp(prefix="water-calibration-"))
    pycolmap.logging.minloglevel = 2
    real = None
    if args.real.is_dir():
        real = real_column(args.real, args.images, size, work)
    else:
        print(f"real frames: {args.real} not found; synthetic columns only")
    synthetic = [synthetic_column(args.preset, level, args.images, size, args.seed, work)
                 for level in levels]
    print(f"{args.preset}, seed {args.seed}, {args.images} frames per set at {size[0]}x{size[1]};"
          f" real: {args.real if real else 'none'} ({len(real.values['RMS contrast']) if real else 0}"
          " frames); * = inside the real frames' range")
    print(table(real, synthetic))
    if args.work is None:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
