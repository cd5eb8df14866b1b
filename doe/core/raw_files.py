"""Camera RAW files as a set's images: which files are RAW, and whether LibRaw reads them.

A folder whose files are all camera RAW files (and holds no JPEG/PNG/TIFF) is a RAW set: its
images are developed by a RAW level (enhancement.raw) before EN → CH → PYR. A folder holding
both keeps being a set of its ordinary images, as it was before RAW sets existed, so no study's
run ids change. LibRaw (through rawpy) does the reading; only the choice of suffixes and the
one-line verdicts are written here.
"""

from __future__ import annotations

from pathlib import Path

from .errors import ImageError

# what LibRaw reads (its list of supported cameras is by maker; these are their files' suffixes)
RAW_SUFFIXES = (".dng", ".cr2", ".cr3", ".crw", ".nef", ".nrw", ".arw", ".srf", ".sr2", ".orf",
                ".raf", ".rw2", ".rwl", ".pef", ".srw", ".x3f", ".3fr", ".fff", ".iiq", ".mef",
                ".mos", ".mrw", ".erf", ".kdc", ".dcr", ".raw")

# CH levels that only a RAW set has: the sensor's green photosites, before any demosaicing
SENSOR_GREEN = "G_raw"
RAW_CHANNELS = (SENSOR_GREEN,)


def is_raw_name(name: str) -> bool:
    return Path(name).suffix.lower() in RAW_SUFFIXES


def list_raw_files(folder: Path) -> list[str]:
    """RAW file names in a folder, sorted (the order SfM sees them in)."""
    return sorted(p.name for p in Path(folder).iterdir() if p.is_file() and is_raw_name(p.name))


def _libraw_message(error: Exception) -> str:
    text = error.args[0] if error.args else str(error)
    return text.decode(errors="replace") if isinstance(text, bytes) else str(text)


def raw_problem(path: Path) -> tuple[int, int, str | None]:
    """(width, height, why LibRaw cannot use it or None) of a RAW file; never raises for a
    bad file. The size is the developed image's (LibRaw's visible area, never rotated: SfM
    sees the stored pixels, as with EXIF orientation of JPEGs). Unpacking the sensor data
    proves the whole file decodes."""
    import rawpy

    if path.stat().st_size == 0:
        return 0, 0, "empty file (0 bytes)"
    try:
        with rawpy.imread(str(path)) as raw:
            raw.raw_image_visible  # noqa: B018  (unpacks: a file cut short fails here)
            return raw.sizes.width, raw.sizes.height, None
    except (rawpy.LibRawError, OSError, ValueError) as error:
        return 0, 0, f"LibRaw cannot read it: {_libraw_message(error)}"


def raw_size(path: Path) -> tuple[int, int]:
    """(width, height) of a RAW file's developed image; ImageError naming the file."""
    width, height, problem = raw_problem(Path(path))
    if problem:
        raise ImageError(f"{path}: {problem}")
    return width, height
