"""Every image of a folder set decoded before the first run, all problems reported at once.

An image is opened with Pillow (header: format, size, colour mode) and then decoded — for a JPEG
at 1/8 scale through libjpeg's DCT scaling (`draft`), so a 24-megapixel photograph costs a few
milliseconds — which proves the whole file is there: a truncated file fails the decode.
OpenCV's imread is not used for this because it returns a partial image for a truncated JPEG
(with only a warning on stderr).

Accepted: 8- and 16-bit, grey (repeated to three bands by the runs), RGB, RGBA, palette images.
Refused: empty files, files that are no image, truncated files, CMYK images (OpenCV's
conversion of CMYK JPEGs ignores the inverted Adobe encoding, so colours would be wrong).

Results are cached by the sha256 of each file's bytes in OUTPUT/cache/image_check.json, so a
second validate hashes the files (fast) and decodes none of them.
"""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from PIL import Image, UnidentifiedImageError

from .atomic import write_bytes_atomic
from .raw_files import raw_problem
from .sets import file_digest

CHECKER_VERSION = 1
MAX_LISTED = 8  # bad images named in the error; the rest are counted


@dataclass(frozen=True)
class ImageInfo:
    """One file's verdict: its size in pixels, and why it cannot be used (None when it can)."""

    name: str
    width: int = 0
    height: int = 0
    problem: str | None = None


def inspect_image(path: Path) -> ImageInfo:
    """Open and decode one image file; never raises for a bad file."""
    if path.stat().st_size == 0:
        return ImageInfo(path.name, problem="empty file (0 bytes)")
    try:
        with Image.open(path) as image:
            width, height = image.size
            if image.mode == "CMYK":
                return ImageInfo(path.name, width, height, "CMYK colour; save it as RGB")
            image.draft("L", (max(1, width // 8), max(1, height // 8)))
            image.load()
    except UnidentifiedImageError:
        return ImageInfo(path.name, problem="not an image file")
    except (OSError, ValueError, SyntaxError) as error:  # Pillow's decoders raise these three
        return ImageInfo(path.name, problem=f"truncated or corrupt ({error})")
    return ImageInfo(path.name, width, height)


def inspect_raw(path: Path) -> ImageInfo:
    """A camera RAW file read by LibRaw (doe.core.raw_files); never raises for a bad file."""
    width, height, problem = raw_problem(path)
    return ImageInfo(path.name, width, height, problem)


def _cache_file(cache_dir: Path) -> Path:
    return Path(cache_dir) / "image_check.json"


def _load_cache(cache_dir: Path | None) -> dict:
    if cache_dir is None or not _cache_file(cache_dir).exists():
        return {}
    try:
        data = json.loads(_cache_file(cache_dir).read_text())
    except (OSError, ValueError):
        return {}  # a damaged cache is only a slower validate
    return data.get("images", {}) if data.get("version") == CHECKER_VERSION else {}


def _save_cache(cache_dir: Path | None, entries: dict) -> None:
    if cache_dir is None:
        return
    blob = json.dumps({"version": CHECKER_VERSION, "images": entries}, sort_keys=True)
    try:
        write_bytes_atomic(_cache_file(cache_dir), blob.encode())
    except OSError:
        pass  # a read-only output folder: validate is only slower next time


def _checked(path: Path, cache: dict, raw: bool) -> tuple[str, ImageInfo]:
    digest = file_digest(path) if path.stat().st_size else "empty"
    if raw:  # LibRaw's verdict on a file is not Pillow's: kept under a key of its own
        digest = "raw:" + digest
    if digest in cache:
        width, height, problem = cache[digest]
        return digest, ImageInfo(path.name, width, height, problem)
    return digest, (inspect_raw if raw else inspect_image)(path)


def check_images(folder: Path, names: list[str], cache_dir: Path | None,
                 workers: int = 8, raw: bool = False) -> list[ImageInfo]:
    """ImageInfo for every name in `folder`, in the order given (decoded in a thread pool:
    Pillow's decoders release the GIL). `raw`: the names are camera RAW files, read by LibRaw."""
    cache = _load_cache(cache_dir)
    with ThreadPoolExecutor(max_workers=workers) as pool:
        results = list(pool.map(lambda name: _checked(Path(folder) / name, cache, raw), names))
    fresh = {digest: [info.width, info.height, info.problem] for digest, info in results
             if digest not in cache}
    if fresh:
        _save_cache(cache_dir, {**cache, **fresh})
    return [info for _, info in results]


def problems_line(infos: list[ImageInfo]) -> str | None:
    """'3 unreadable images: a.png (empty file (0 bytes)), …' or None when all are fine."""
    bad = [info for info in infos if info.problem]
    if not bad:
        return None
    listed = ", ".join(f"{info.name} ({info.problem})" for info in bad[:MAX_LISTED])
    more = f" and {len(bad) - MAX_LISTED} more" if len(bad) > MAX_LISTED else ""
    noun = "image" if len(bad) == 1 else "images"
    return f"{len(bad)} unreadable {noun}: {listed}{more}"


def sizes_line(infos: list[ImageInfo]) -> str | None:
    """'images of 2 sizes: 640x480 (12, e.g. a.png), 480x640 (2, e.g. k.png)' or None."""
    by_size: dict[tuple[int, int], list[str]] = {}
    for info in infos:
        by_size.setdefault((info.width, info.height), []).append(info.name)
    if len(by_size) < 2:
        return None
    parts = [f"{w}x{h} ({len(names)}, e.g. {names[0]})"
             for (w, h), names in sorted(by_size.items(), key=lambda item: -len(item[1]))]
    return f"images of {len(by_size)} sizes: {', '.join(parts[:MAX_LISTED])}"
