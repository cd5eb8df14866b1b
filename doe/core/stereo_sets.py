"""Stereo sets: a fixed two-camera rig's capture of one object, for TECH (passive / active) runs.

A folder set with `stereo:` holds, under its `path`,
    passive: one image per camera ('passive/{cam}.png' by default: passive/left.png, …)
    active:  each camera's structured-light sequence in projection order
             ('active/{cam}_{index}.png': active/left_00.png, …; {index} is the number)
and names the rig's calibration file (`doe calibrate --stereo` writes one) and, optionally, the
object's mask in the left image (white = object; the stand-in for a manual lasso) and which
accuracy sample the object is (plane or cylinder: the fit residual). A synthetic tank set
(`synthetic: {preset: tank_*}`) is laid out the same way and carries its true rig instead.

read_stereo_folder(folder, spec) -> StereoCapture (file lists, checked), or StereoSetError with
one line naming the file or key. check_stereo_study(study) checks what only the whole study
can: stereo sets and SfM sets are not mixed, TECH and CLAY are where they mean something, and
the techniques without a pyramid level (active decoding) run at PYR's first level only.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from . import registry
from .calibration_file import CalibrationFileError, read_rig_calibration
from .errors import DoeError
from .images import image_size
from .schema import ConstraintSpec

CAMERAS = ("left", "right")
PASSIVE_PATTERN = "passive/{cam}.png"
ACTIVE_PATTERN = "active/{cam}_{index}.png"
SAMPLES = ("plane", "cylinder")
TRUTH_FILES = ("truth.json", "depth_left.npy")


class StereoSetError(DoeError):
    """A stereo set that cannot be used; `key` is the set's key the message is about."""

    def __init__(self, key: str, message: str):
        self.key = key
        super().__init__(message)


@dataclass(frozen=True)
class StereoCapture:
    """The files of a stereo set: the passive pair (or ()), each camera's active sequence
    (or ((), ())), the calibration file, the left object mask and the accuracy sample."""

    passive: tuple[str, ...]
    active: tuple[tuple[str, ...], tuple[str, ...]]
    calibration: str | None
    mask: str | None = None
    sample: str | None = None
    # a tank's truth.json and left depth map in the folder (doe synth's layout): the reference
    # surface and object mask a run measures against, so part of the set's fingerprint
    truth: tuple[str, ...] = ()

    def files(self) -> list[str]:
        return [*self.passive, *self.active[0], *self.active[1],
                *(f for f in (self.calibration, self.mask) if f), *self.truth]

    @property
    def image_count(self) -> int:
        return len(self.passive) + len(self.active[0]) + len(self.active[1])

    def describe(self) -> str:
        """'passive pair and 18-frame sequences, calibration rig.yaml' for `doe validate`."""
        parts = (["passive pair"] if self.passive else []) + \
            ([f"{len(self.active[0])}-frame sequences"] if self.active[0] else [])
        return " and ".join(parts) + (f", calibration {Path(self.calibration).name}"
                                      if self.calibration else "")

    def to_dict(self) -> dict:
        return {"passive": list(self.passive), "active": [list(a) for a in self.active],
                "calibration": self.calibration, "mask": self.mask, "sample": self.sample,
                "truth": list(self.truth)}

    @classmethod
    def from_dict(cls, data: dict) -> "StereoCapture":
        return cls(tuple(data["passive"]), tuple(tuple(a) for a in data["active"]),
                   data.get("calibration"), data.get("mask"), data.get("sample"),
                   tuple(data.get("truth", ())))


def read_stereo_folder(folder: Path, spec, base: Path) -> StereoCapture:
    """The capture a folder stereo set's `stereo:` describes, every check made."""
    if spec.calibration is None:
        raise StereoSetError("calibration", "a stereo set needs its rig's calibration: "
                             "`stereo: {calibration: FILE}` (doe calibrate --stereo LEFT RIGHT "
                             "writes one)")
    if not folder.is_dir():
        raise StereoSetError("path", f"no such folder: {folder}")
    passive, active = find_capture(folder, spec.passive, spec.active, tuple(spec.cameras))
    calibration = (base / spec.calibration).resolve()
    size = _calibrated_size(calibration)
    first = passive[0] if passive else active[0][0]
    actual = image_size(Path(first))
    if tuple(actual) != tuple(size):
        raise StereoSetError("calibration", f"{calibration} was calibrated on "
                             f"{size[0]}x{size[1]} images, the set's images are "
                             f"{actual[0]}x{actual[1]} ({first})")
    mask = None
    if spec.mask is not None:
        mask = (folder / spec.mask).resolve()
        if not mask.is_file():
            raise StereoSetError("mask", f"no such mask image: {mask}")
        if tuple(image_size(mask)) != tuple(actual):
            raise StereoSetError("mask", f"mask {mask} is not {actual[0]}x{actual[1]} px")
    if spec.sample is not None and spec.sample not in SAMPLES:
        raise StereoSetError("sample", f"sample: {spec.sample!r} is not one of "
                             f"{', '.join(SAMPLES)}")
    truth = tuple(str(folder / name) for name in TRUTH_FILES) \
        if all((folder / name).is_file() for name in TRUTH_FILES) else ()
    return StereoCapture(passive, active, str(calibration), str(mask) if mask else None,
                         spec.sample, truth)


def find_capture(folder: Path, passive: str | None = None, active: str | None = None,
                 cameras=CAMERAS):
    """(passive pair, active sequences) of the files in `folder` matching the patterns (the
    defaults: the layout of a synthetic tank set); StereoSetError when there are none."""
    pair = _passive(folder, passive or PASSIVE_PATTERN, cameras)
    sequences = _active(folder, active or ACTIVE_PATTERN, cameras)
    if not pair and not any(sequences):
        raise StereoSetError("passive", f"no stereo images in {folder}: neither "
                             f"{passive or PASSIVE_PATTERN} nor {active or ACTIVE_PATTERN} "
                             f"matches a file")
    return pair, sequences


def _passive(folder: Path, pattern: str, cameras) -> tuple[str, ...]:
    if "{cam}" not in pattern or "{" in pattern.replace("{cam}", ""):
        raise StereoSetError("passive", f"passive: {pattern!r} names the pair by {{cam}} "
                             f"alone, e.g. 'passive/{{cam}}.png'")
    found = [folder / pattern.replace("{cam}", cam) for cam in cameras]
    present = [path.is_file() for path in found]
    if any(present) and not all(present):
        missing = found[present.index(False)]
        raise StereoSetError("passive", f"the passive pair is incomplete: no {missing}")
    return tuple(str(path) for path in found) if all(present) else ()


def _active(folder: Path, pattern: str, cameras) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Each camera's frames matching the pattern, in the order of their {index} numbers."""
    if "{index}" not in pattern or "{cam}" not in pattern or \
            "{" in pattern.replace("{cam}", "").replace("{index}", ""):
        raise StereoSetError("active", f"active: {pattern!r} names the frames by {{cam}} and "
                             f"{{index}} alone, e.g. 'active/{{cam}}_{{index}}.png'")
    sequences = []
    for cam in cameras:
        name = pattern.replace("{cam}", cam)
        where = (folder / name).parent
        if "{index}" in str(Path(name).parent):
            raise StereoSetError("active", f"active: {pattern!r}: {{index}} belongs in the file "
                                 f"name, not in a folder")
        regex = re.compile(re.escape(Path(name).name).replace(r"\{index\}", r"(\d+)") + "$")
        frames = sorted(((int(m.group(1)), path) for path in where.glob("*")
                         if (m := regex.match(path.name))), key=lambda item: item[0]) \
            if where.is_dir() else []
        sequences.append(tuple(str(path) for _, path in frames))
    left, right = sequences
    if left and (len(left) < 4 or len(left) % 2):
        raise StereoSetError("active", f"{len(left)} active images per camera in {folder}: a "
                             f"gray-code sequence is a white and a black frame, then each "
                             f"bit's pattern and its inverse (an even count, at least 4)")
    if len(left) != len(right):
        raise StereoSetError("active", f"pattern sequences of unequal length in {folder}: "
                             f"{cameras[0]} has {len(left)} images, {cameras[1]} "
                             f"{len(right)}; both cameras record the same sequence")
    return left, right


def _calibrated_size(calibration: Path) -> tuple[int, int]:
    if not calibration.is_file():
        raise StereoSetError("calibration", f"no such calibration file: {calibration}")
    try:
        left, *_ = read_rig_calibration(calibration)
    except CalibrationFileError as error:
        raise StereoSetError("calibration", str(error)) from None
    return tuple(left["image_size"])


def check_stereo_study(study) -> None:
    """What stereo sets ask of the whole study (StudyError naming the key)."""
    stereo = {name for name, image_set in study.sets.items() if image_set.is_stereo}
    roles = {factor.role: factor for factor in study.factors.values()}
    if not stereo:
        for role in ("TECH", "CLAY"):
            if role in roles:
                raise study.error(("factors", roles[role].name), f"{role} levels belong to "
                                  f"stereo sets (a folder set with `stereo:` or a tank_* "
                                  f"synthetic set); this study has none")
        return
    if stereo != set(study.sets):
        other = next(name for name in study.sets if name not in stereo)
        raise study.error(("sets", other), "a study's sets are all stereo sets or none: "
                          f"{other} is an SfM image set, {sorted(stereo)[0]} a stereo set")
    if "TECH" not in roles:
        raise study.error(("factors",), "a study of stereo sets needs a TECH factor, e.g. "
                          "TECH: [PASSIVE, ACTIVE]")
    for role in ("EN", "FUSION", "RAW", "FRAMES"):
        if role in roles:
            raise study.error(("factors", roles[role].name), f"{role} levels act on SfM image "
                              f"sets; stereo runs take TECH, CLAY, CH and PYR")
    if "CLAY" in roles:
        real = next((name for name in stereo if not study.sets[name].is_synthetic), None)
        if real is not None:
            raise study.error(("factors", roles["CLAY"].name), f"CLAY sets the water of "
                              f"synthetic tank sets; {real} is a folder: give one set per "
                              f"turbidity and a SET factor instead")
    _check_channels_and_levels(study, roles)
    _check_captures(study, stereo, roles["TECH"])
    _level_once(study, roles)
    _stereo_goals(study)


# the selection's goals for stereo runs when the study names none: a dense cloud that covers
# the object and lies on it, weighted over few outliers and density for its own sake
STEREO_GOALS = {"coverage_pct": ("max", 2.0), "error_abs_mm": ("min", 2.0),
                "points_per_100px": ("max", 1.0), "deleted_pct": ("min", 1.0)}


def _stereo_goals(study) -> None:
    from .schema import GoalSpec

    if "goals" not in study.spec.selection.model_fields_set:
        study.spec.selection.goals = {name: GoalSpec(goal=goal, weight=weight)
                                      for name, (goal, weight) in STEREO_GOALS.items()}


def _check_captures(study, stereo, tech) -> None:
    """Each folder set holds what every TECH level reads: the pair, or the sequences."""
    techniques = registry.techniques()
    for name in sorted(stereo):
        capture = study.sets[name].stereo
        if capture is None:       # a synthetic tank set renders both
            continue
        held = {"passive": bool(capture.passive), "active": bool(capture.active[0])}
        for level in tech.levels:
            needs = techniques[level.value].needs
            if not held[needs]:
                raise study.error(("sets", name, "stereo", needs), f"{tech.name} = {level.name} "
                                  f"reads the {needs} images, and set {name} has none "
                                  f"(its {needs}: pattern matches no file)")


def _check_channels_and_levels(study, roles) -> None:
    """Every technique takes every CH level and (if it matches at one) every PYR level."""
    techniques = registry.techniques()
    channels = [level.name for level in roles["CH"].levels] if "CH" in roles else ["RGB"]
    pyramid = roles.get("PYR")
    for tech in roles["TECH"].levels:
        technique = techniques[tech.value]
        levels = [level.value for level in pyramid.levels] if pyramid and \
            technique.takes_level else [0]
        for channel in channels:
            for level in levels:
                try:
                    technique.parameters(tech.params, channel=channel, level=level)
                except ValueError as error:
                    key = str(error).split(":", 1)[0]
                    factor = {"channel": roles.get("CH"), "level": pyramid}.get(key)
                    name = factor.name if factor is not None else roles["TECH"].name
                    raise study.error(("factors", name), f"{tech.name}: {error}") from None


def _level_once(study, roles) -> None:
    """Techniques that take no pyramid level run at the PYR factor's first level only: their
    other PYR levels would be the same runs under another name."""
    pyramid, tech = roles.get("PYR"), roles["TECH"]
    if pyramid is None or len(pyramid.levels) < 2:
        return
    techniques = registry.techniques()
    flat = [level.name for level in tech.levels if not techniques[level.value].takes_level]
    if flat:
        study.spec.constraints.append(ConstraintSpec(
            when={tech.name: flat}, then={pyramid.name: [pyramid.levels[0].name]},
            reason=f"{pyramid.name} sets the matching level of passive techniques only"))
