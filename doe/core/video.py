"""Video sets: frames taken from a clip (OpenCV's decoder), chosen, and written once as images.

A set's ``frames:`` selection has up to three parts, applied in this order:

- sampling — ``every: 0.5s`` (one frame per half second), ``every: 3`` (every third frame) or
  ``count: 60`` (60 frames spread evenly over the clip); without one, every frame is a candidate;
- ``select: sharp`` — blur rejection: a candidate is dropped when the variance of its Laplacian
  is under ``sharpness`` (default 0.5) times the median of its neighbours' (a window of
  candidates, so a change of scene content along the clip does not move the bar);
- ``overlap: 0.6`` — keyframes: features of the last kept frame are tracked through the
  candidates that follow, and the last frame that still holds at least that share of them is
  kept (then tracking starts again from it).

OpenCV decodes, detects corners and tracks them (VideoCapture, Laplacian, goodFeaturesToTrack,
calcOpticalFlowPyrLK); what is written here is only the choice of frames built on those.
The kept frames are lossless PNGs named by their frame index (``frame_000042.png``, so file-name
order is time order, which sequential matching relies on) with ``frames.json`` beside them:
each frame's index, time and sharpness, and which candidates were dropped as blurred.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Iterator

import cv2
import numpy as np

from .atomic import atomic_folder
from .errors import DoeError

# Bump when the frames chosen or written for the same clip and selection change: it is part of
# the set's fingerprint, so of every run id on a video set.
FRAMES_VERSION = "1"
FRAMES_JSON = "frames.json"
DEFAULT_SHARPNESS = 0.5
SHARPNESS_WINDOW = 9            # candidates around a frame whose median sharpness is the bar
TRACKED_CORNERS = 400
TRACK_ERROR_PX = 1.0            # forward-backward disagreement above which a track is lost


class VideoError(DoeError, ValueError):
    """A clip that cannot be decoded or a selection that cannot be met; `key` is the set's key
    the problem belongs to (``video``, ``frames`` or ``frames.<part>``)."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


@dataclass(frozen=True)
class Frame:
    index: int               # position in the clip, from 0
    time_s: float | None     # index / frame rate (None when the clip states no frame rate)


# ---------------------------------------------------------------- the selection, normalised

def normalise_selection(raw: dict | None) -> dict:
    """The `frames:` mapping in one canonical form (what the set's fingerprint hashes), so two
    spellings of the same selection give the same run ids: ``every_s`` or ``every_frames`` or
    ``count``; ``select`` with its ``sharpness``; ``overlap``."""
    raw = {key: value for key, value in (raw or {}).items() if value is not None}
    out: dict = {}
    if "every" in raw and "count" in raw:
        raise VideoError("frames", "`every` and `count` both say which frames to sample: "
                         "give one of them")
    if "every" in raw:
        out.update(_every(raw["every"]))
    if "count" in raw:
        out["count"] = int(raw["count"])
    if "sharpness" in raw and raw.get("select") != "sharp":
        raise VideoError("frames.sharpness", "`sharpness` is the blur bar of `select: sharp`: "
                         "add it or drop `sharpness`")
    if raw.get("select") == "sharp":
        out["select"] = "sharp"
        out["sharpness"] = float(raw.get("sharpness", DEFAULT_SHARPNESS))
    if "overlap" in raw:
        out["overlap"] = float(raw["overlap"])
    return out


def _every(value) -> dict:
    if isinstance(value, bool):
        value = str(value)
    if isinstance(value, int) and value >= 1:
        return {"every_frames": value}
    match = re.fullmatch(r"\s*(\d+(?:\.\d*)?|\.\d+)\s*s\s*", str(value))
    if match and float(match.group(1)) > 0:
        return {"every_s": float(match.group(1))}
    raise VideoError("frames.every", f"{value!r}: say `every: 0.5s` (seconds) or `every: 3` "
                     f"(every third frame)")


def describe_selection(selection: dict) -> str:
    """'every 0.5 s, sharp (0.5), overlap 0.6' — for messages and `doe validate`."""
    parts = []
    if "every_s" in selection:
        parts.append(f"every {selection['every_s']:g} s")
    elif "every_frames" in selection:
        parts.append(f"every {selection['every_frames']} frames")
    elif "count" in selection:
        parts.append(f"{selection['count']} frames spread evenly")
    else:
        parts.append("every frame")
    if selection.get("select") == "sharp":
        parts.append(f"sharp ({selection['sharpness']:g} of the neighbours' median)")
    if "overlap" in selection:
        parts.append(f"overlap {selection['overlap']:g}")
    return ", ".join(parts)


# ---------------------------------------------------------------- reading the clip

def open_video(path: Path) -> cv2.VideoCapture:
    """An opened capture whose first frame decodes, else VideoError naming the file."""
    path = Path(path)
    if not path.is_file():
        raise VideoError("video", f"no such video file: {path}")
    capture = cv2.VideoCapture(str(path))
    if not capture.isOpened() or not capture.grab():
        capture.release()
        raise VideoError("video", f"{path}: cannot decode this video (OpenCV finds no frame "
                         f"in it)")
    capture.release()
    return cv2.VideoCapture(str(path))


def frame_rate(path: Path) -> float | None:
    capture = open_video(path)
    fps = capture.get(cv2.CAP_PROP_FPS)
    capture.release()
    return fps if fps and math.isfinite(fps) and fps > 0 else None


def count_frames(path: Path) -> int:
    """Frames that really decode: containers' stated counts can be wrong, and `count:` spreads
    its frames over the real length."""
    capture, total = open_video(path), 0
    while capture.grab():
        total += 1
    capture.release()
    return total


def sampled(index: int, selection: dict, fps: float | None, spread: frozenset = frozenset()
            ) -> bool:
    """Whether frame `index` is a candidate under the selection's sampling (`spread`: the
    indices `count:` picks, from `spread_indices`)."""
    if "every_frames" in selection:
        return index % selection["every_frames"] == 0
    if "every_s" in selection:
        # the first frame of each interval of every_s seconds
        per_frame = 1.0 / (fps * selection["every_s"])
        return index == 0 or math.floor(index * per_frame + 1e-9) != \
            math.floor((index - 1) * per_frame + 1e-9)
    if "count" in selection:
        return index in spread
    return True


def spread_indices(count: int, total: int) -> frozenset:
    """`count` frame indices spread evenly from the first frame to the last."""
    return frozenset(int(i) for i in np.round(np.linspace(0, total - 1, min(count, total))))


def candidates(path: Path, selection: dict) -> Iterator[tuple[Frame, np.ndarray]]:
    """(frame, BGR image) of every sampled frame, in clip order."""
    fps = frame_rate(path)
    if "every_s" in selection and fps is None:
        raise VideoError("frames.every", f"{path} states no frame rate: sample with "
                         f"`every: N` (frames) or `count:` instead of seconds")
    spread = spread_indices(selection["count"], count_frames(path)) \
        if "count" in selection else frozenset()
    capture, index = open_video(path), 0
    try:
        while capture.grab():
            if sampled(index, selection, fps, spread):
                ok, image = capture.retrieve()
                if not ok:
                    raise VideoError("video", f"{path}: frame {index} does not decode")
                yield Frame(index, index / fps if fps else None), image
            index += 1
    finally:
        capture.release()


def grey(image: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY) if image.ndim == 3 else image


# ---------------------------------------------------------------- blur rejection

def sharpness(image: np.ndarray) -> float:
    """Variance of the Laplacian: high where edges are crisp, low in a blurred frame."""
    return float(cv2.Laplacian(grey(image), cv2.CV_64F).var())


def blurred(values: list[float], ratio: float, window: int = SHARPNESS_WINDOW) -> list[bool]:
    """For each value, whether it is under `ratio` times the median of the `window` values
    centred on it (fewer at the ends)."""
    half = window // 2
    return [value < ratio * float(np.median(values[max(0, i - half):i + half + 1]))
            for i, value in enumerate(values)]


# ---------------------------------------------------------------- keyframes by overlap

class _Tracks:
    """Corners of a reference frame, followed from frame to frame."""

    def __init__(self, reference: np.ndarray):
        corners = cv2.goodFeaturesToTrack(reference, TRACKED_CORNERS, 0.01, 7)
        self.points = corners if corners is not None else np.empty((0, 1, 2), np.float32)
        self.start = len(self.points)
        self.last = reference

    def follow(self, image: np.ndarray) -> float:
        """Track into `image`; the share of the reference's corners still followed."""
        if len(self.points):
            ahead, found, _ = cv2.calcOpticalFlowPyrLK(self.last, image, self.points, None)
            back, found_back, _ = cv2.calcOpticalFlowPyrLK(image, self.last, ahead, None)
            # LK reports many wrong tracks as found; a track that does not come back to its
            # start is counted as lost
            error = np.linalg.norm((back - self.points).reshape(-1, 2), axis=1)
            height, width = image.shape[:2]
            inside = ((ahead[:, 0, 0] >= 0) & (ahead[:, 0, 0] < width)
                      & (ahead[:, 0, 1] >= 0) & (ahead[:, 0, 1] < height))
            good = (found[:, 0] == 1) & (found_back[:, 0] == 1) & (error < TRACK_ERROR_PX) \
                & inside
            self.points = ahead[good]
        self.last = image
        return len(self.points) / self.start if self.start else 0.0


def keyframes(frames: Iterable[tuple[Frame, np.ndarray]], overlap: float
              ) -> Iterator[tuple[Frame, np.ndarray]]:
    """The frames to keep so that each one still holds `overlap` of the last kept frame's
    tracked corners: the first frame, then, whenever a frame falls under the share, the frame
    before it (or that frame itself when the one before is the last kept)."""
    tracks, previous, previous_kept = None, None, False
    for frame, image in frames:
        grey_image = grey(image)
        if tracks is None:
            yield frame, image
            tracks, previous, previous_kept = _Tracks(grey_image), (frame, image, grey_image), True
            continue
        share = tracks.follow(grey_image)
        kept = False
        if share < overlap and not previous_kept:
            yield previous[0], previous[1]
            tracks = _Tracks(previous[2])
            share = tracks.follow(grey_image)
        if share < overlap:
            yield frame, image
            tracks, kept = _Tracks(grey_image), True
        previous, previous_kept = (frame, image, grey_image), kept


# ---------------------------------------------------------------- the frames, written once

def frame_name(frame: Frame) -> str:
    return f"frame_{frame.index:06d}.png"


def blurred_frames(path: Path, selection: dict) -> tuple[dict[int, float], set[int]]:
    """(sharpness of every candidate, the indices `select: sharp` drops); nothing without
    `select: sharp`. A pass over the clip of its own, so each frame is judged against its
    neighbours while no more than one frame is held in memory."""
    if selection.get("select") != "sharp":
        return {}, set()
    scored = [(frame.index, sharpness(image)) for frame, image in candidates(path, selection)]
    flags = blurred([value for _, value in scored], selection["sharpness"])
    return dict(scored), {index for (index, _), flag in zip(scored, flags) if flag}


def select_frames(path: Path, selection: dict, drop: set[int] = frozenset()
                  ) -> Iterator[tuple[Frame, np.ndarray]]:
    """(frame, BGR image) of the frames the selection keeps, in clip order: the candidates
    but those in `drop` (blurred), thinned to keyframes when the selection has `overlap`."""
    chosen = ((frame, image) for frame, image in candidates(path, selection)
              if frame.index not in drop)
    if "overlap" in selection:
        chosen = keyframes(chosen, selection["overlap"])
    return chosen


def extract_frames(path: Path, selection: dict, folder: Path) -> list[str]:
    """Write the kept frames and frames.json into `folder` (whole or not at all) and return the
    frame names; when frames.json is already there, only read it. VideoError when the clip does
    not decode or fewer than two frames are kept."""
    folder = Path(folder)
    done = folder / FRAMES_JSON
    if done.exists():
        return [entry["name"] for entry in json.loads(done.read_text())["frames"]]
    with atomic_folder(folder) as partial:
        values, drop = blurred_frames(path, selection)
        entries = []
        for frame, image in select_frames(path, selection, drop):
            ok, data = cv2.imencode(".png", image)
            if not ok:
                raise VideoError("video", f"{path}: frame {frame.index} cannot be encoded")
            (partial / frame_name(frame)).write_bytes(data.tobytes())
            entries.append({"name": frame_name(frame), "index": frame.index,
                            "time_s": frame.time_s,
                            "sharpness": round(values.get(frame.index, sharpness(image)), 3)})
        if len(entries) < 2:
            raise VideoError("frames", f"the selection ({describe_selection(selection)}) keeps "
                             f"{len(entries)} frame{'' if len(entries) == 1 else 's'} of "
                             f"{path.name}; SfM needs two or more")
        (partial / FRAMES_JSON).write_text(json.dumps(
            {"video": path.name, "fps": frame_rate(path), "selection": selection,
             "version": FRAMES_VERSION, "frames": entries,
             "blurred": sorted(drop)}, indent=1) + "\n")
    return [entry["name"] for entry in entries]
