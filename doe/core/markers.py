"""Square fiducial markers of known size: which dictionaries there are, and `DICT:SIZE`.

The dictionaries are OpenCV's own (cv2.aruco, opencv-contrib): ArUco `4x4_50` … `7x7_1000`,
`aruco_original`, `aruco_mip_36h12` and the AprilTag families `apriltag_16h5` … `apriltag_36h11`,
named as OpenCV's DICT_ constants are, lower case and without the prefix. The list is read from
cv2.aruco, so it cannot drift from what the installed OpenCV can draw and detect. The generator
of synthetic scenes draws markers through it and the final model detects them through it.

A ChArUco board (`charuco:COLSxROWS:SQUARE[:MARKER[:DICT]]`) is the other kind: a chessboard of
COLS×ROWS squares of side SQUARE with a marker in every white square, whose inner corners
cv2.aruco names by id. Its marker side only seeds the detector's first guess of each corner
(the corner is then refined on the image), so it defaults to 3/4 of the square, a common
printed ratio; its dictionary defaults to 4x4_50, as `doe calibrate --board charuco:` does.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

from .calibration_boards import MIN_CHARUCO_CORNERS, CharucoBoard
from .errors import DoeError, did_you_mean

# metres per unit; the marker size is stored in metres, like the synthetic scenes
_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001, "": 1.0}


@functools.lru_cache(maxsize=1)
def dictionary_ids() -> dict[str, int]:
    """name ('4x4_50', 'apriltag_36h11', …) → OpenCV's predefined dictionary constant."""
    import cv2

    return {name[len("DICT_"):].lower(): getattr(cv2.aruco, name)
            for name in dir(cv2.aruco) if name.startswith("DICT_")}


def check_dictionary(name: str, option: str = "markers") -> str:
    """The dictionary's canonical name; DoeError naming `option` for an unknown one."""
    canonical = str(name).strip().lower()
    if canonical.startswith("dict_"):
        canonical = canonical[len("dict_"):]
    names = dictionary_ids()
    if canonical not in names:
        raise DoeError(f"{option}: unknown marker dictionary {name!r}; one of "
                       f"{', '.join(sorted(names))}{did_you_mean(canonical, list(names))}")
    return canonical


def dictionary(name: str):
    """The cv2.aruco.Dictionary of a (canonical) name."""
    import cv2

    return cv2.aruco.getPredefinedDictionary(dictionary_ids()[check_dictionary(name)])


@dataclass(frozen=True)
class MarkerSpec:
    """Markers to look for: their dictionary and the side of the black square in metres
    (None: the markers only locate control points, they give no scale bars)."""

    dictionary: str
    size: float | None

    def text(self) -> str:
        return self.dictionary if self.size is None else f"{self.dictionary}:{self.size:g}m"


def parse_size(text: str, option: str) -> float:
    """'0.15', '0.15m', '15cm' or '150mm' → 0.15 (metres, > 0)."""
    match = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*(m|cm|mm)?\s*",
                         str(text))
    value = float(match.group(1)) * _UNITS[match.group(2) or ""] if match else 0.0
    if not value > 0:
        raise DoeError(f"{option}: expected a marker size such as 0.15m, 15cm or 150mm, "
                       f"got {text!r}")
    return value


@dataclass(frozen=True)
class BoardSpec:
    """A ChArUco board: (columns, rows) of squares, the square's and the marker's side (m) and
    the markers' dictionary. `size` is the square: the distance between neighbouring corners,
    what its scale bars measure."""

    squares: tuple[int, int]
    size: float
    marker: float
    dictionary: str = "4x4_50"

    def text(self) -> str:
        cols, rows = self.squares
        return f"charuco:{cols}x{rows}:{self.size:g}m:{self.marker:g}m:{self.dictionary}"

    def board(self) -> CharucoBoard:
        """The board as `doe calibrate` builds it (its detector and corner ids included)."""
        return CharucoBoard(self.squares, self.size, self.marker,
                            "DICT_" + self.dictionary.upper())


BOARD_PREFIX = "charuco"
BOARD_FORM = "charuco:COLSxROWS:SQUARE[:MARKER[:DICT]], e.g. charuco:5x7:30mm"
MARKER_SHARE = 0.75     # the marker's side when not given, as a share of the square's


def parse_board(text: str, option: str = "--markers") -> BoardSpec:
    """'charuco:5x7:30mm' → BoardSpec((5, 7), 0.03, 0.0225, '4x4_50'); a MARKER and a DICT
    may follow. DoeError (one line, naming `option`) for anything else."""
    parts = [part.strip() for part in str(text).split(":")]
    squares = re.fullmatch(r"(\d+)\s*[xX×]\s*(\d+)", parts[1]) if len(parts) > 1 else None
    if not 3 <= len(parts) <= 5 or squares is None:
        raise DoeError(f"{option}: a ChArUco board is {BOARD_FORM}; got {text!r}")
    cols, rows = int(squares[1]), int(squares[2])
    # the detector (doe calibrate's) keeps a view with at least MIN_CHARUCO_CORNERS corners
    if min(cols, rows) < 2 or (cols - 1) * (rows - 1) < MIN_CHARUCO_CORNERS:
        raise DoeError(f"{option} {text}: {max(cols - 1, 0) * max(rows - 1, 0)} inner "
                       f"corner(s); a view needs {MIN_CHARUCO_CORNERS}, so give at least 3x4 "
                       "squares")
    size = parse_size(parts[2], option)
    # an empty MARKER (charuco:5x7:30mm::5x5_100) is the default too
    marker = parse_size(parts[3], option) if len(parts) > 3 and parts[3] else MARKER_SHARE * size
    if marker >= size:
        raise DoeError(f"{option} {text}: a marker lies inside a square, so its side must be "
                       f"smaller than the square's ({size:g} m)")
    name = check_dictionary(parts[4], option) if len(parts) > 4 else "4x4_50"
    available, needed = len(dictionary(name).bytesList), cols * rows // 2
    if needed > available:
        raise DoeError(f"{option} {text}: a {cols}x{rows} board holds {needed} markers, "
                       f"the dictionary {name} {available}")
    return BoardSpec((cols, rows), size, marker, name)


def parse_markers(text: str, option: str = "--markers") -> MarkerSpec | BoardSpec:
    """'4x4_50:0.10m' → MarkerSpec('4x4_50', 0.10); '4x4_50' alone → size None;
    'charuco:…' → BoardSpec (parse_board)."""
    name, sep, size = str(text).partition(":")
    if name.strip().lower() == BOARD_PREFIX:
        return parse_board(text, option)
    return MarkerSpec(check_dictionary(name, option), parse_size(size, option) if sep else None)
