"""Video sets: a clip encoded here from a synthetic scene's frames, chosen and run through
real pycolmap; the run ids follow the clip's bytes and the selection; bad input is one line."""

from __future__ import annotations

import json
import shutil

import cv2
import pytest

from doe.cli import main
from doe.core.grid import expand
from doe.core.study import load_study
from doe.core.video import candidates, keyframes, normalise_selection
from runners.store import read_results
from scenes.generate import generate_set

FPS = 4.0
FRAMES = 24
BLURRED = (5, 11, 17)      # frames the fixture blurs on purpose


def _write_clip(path, images, blur=BLURRED):
    height, width = images[0].shape[:2]
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), FPS, (width, height))
    assert writer.isOpened()
    for index, image in enumerate(images):
        # a strong defocus-like blur: the scene's texture is gone, as in a frame shot in motion
        writer.write(cv2.GaussianBlur(image, (0, 0), 3) if index in blur else image)
    writer.release()
    return path


@pytest.fixture(scope="module")
def scene_frames(tmp_path_factory):
    """A close-range pass in clear water, 24 overlapping views: well inside what SfM can do."""
    folder = generate_set(tmp_path_factory.mktemp("scene") / "set", preset="close_range",
                          images=FRAMES, size="480x360", turbidity="clear", seed=1)
    return [cv2.imread(str(p)) for p in sorted((folder / "images").iterdir())]


@pytest.fixture
def clip(tmp_path, scene_frames):
    return _write_clip(tmp_path / "clip.avi", scene_frames)


def _study(folder, dive: str, extra: str = "", name: str = "dive"):
    path = folder / "study.yaml"
    path.write_text(f"name: v\nsets:\n  {name}: {dive}\nfactors:\n  EN: [OR]\n{extra}")
    return path


def _frames_json(study) -> dict:
    return json.loads((study.sets["dive"].folder / "frames.json").read_text())


def test_a_video_set_registers_and_select_sharp_drops_the_blurred_frames(tmp_path, clip, capsys):
    path = _study(tmp_path, "{video: clip.avi, frames: {select: sharp}}")
    study = load_study(path)
    kept = [i for i in range(FRAMES) if i not in BLURRED]
    assert study.sets["dive"].images == tuple(f"frame_{i:06d}.png" for i in kept)
    record = _frames_json(study)
    assert record["blurred"] == list(BLURRED)
    assert [f["time_s"] for f in record["frames"]] == pytest.approx([i / FPS for i in kept])
    [run] = expand(study)
    assert run.spec.sfm == {"matcher": "sequential"}     # a video's default matcher
    assert main(["run", str(path)]) == 0
    assert "1 runs: 0 already done, 1 run now (1 ok)" in capsys.readouterr().out
    [row] = read_results(study.output).itertuples()
    assert row.status == "ok" and row.num_images == len(kept)
    assert row.num_registered == len(kept)


def test_sampling_and_overlap_choose_frames_in_clip_order(clip):
    def indices(frames):
        return [frame.index for frame, _ in frames]

    assert indices(candidates(clip, normalise_selection({"every": 3}))) == list(range(0, 24, 3))
    # 4 frames a second: one each half second is every second frame
    assert indices(candidates(clip, normalise_selection({"every": "0.5s"}))) == \
        list(range(0, 24, 2))
    assert indices(candidates(clip, normalise_selection({"count": 4}))) == [0, 8, 15, 23]
    sharp = [(f, image) for f, image in candidates(clip, {}) if f.index not in BLURRED]
    chosen = indices(keyframes(sharp, 0.6))
    assert chosen[0] == 0 and 2 <= len(chosen) < len(sharp) and chosen == sorted(chosen)
    # a stricter overlap keeps more frames
    assert len(indices(keyframes(sharp, 0.9))) > len(chosen)


def test_run_ids_follow_the_clip_bytes_and_the_selection_only(tmp_path, clip, scene_frames):
    def ids(folder, dive, name="dive"):
        return [run.run_id for run in expand(load_study(_study(folder, dive, name=name)))]

    base = ids(tmp_path, "{video: clip.avi, frames: {select: sharp}}")
    # the same selection spelled with its default, the clip under another name, another
    # set name: the same runs
    assert ids(tmp_path, "{video: clip.avi, frames: {select: sharp, sharpness: 0.5}}") == base
    shutil.copy(clip, tmp_path / "renamed.avi")
    assert ids(tmp_path, "{video: renamed.avi, frames: {select: sharp}}") == base
    assert ids(tmp_path, "{video: clip.avi, frames: {select: sharp}}", name="reef") == base
    assert ids(tmp_path, "{video: clip.avi, frames: {select: sharp, sharpness: 0.3}}") != base
    assert ids(tmp_path, "{video: clip.avi, frames: {select: sharp, every: 2}}") != base
    other = tmp_path / "other"
    other.mkdir()
    _write_clip(other / "clip.avi", scene_frames, blur=(5, 11))   # one frame changed
    assert ids(other, "{video: clip.avi, frames: {select: sharp}}") != base


def test_an_explicit_matcher_wins_over_the_video_default(tmp_path, clip):
    study = load_study(_study(tmp_path, "{video: clip.avi, frames: {every: 2}}",
                              "sfm: {matcher: exhaustive}\n"))
    assert [run.spec.sfm["matcher"] for run in expand(study)] == ["exhaustive"]
    # exhaustive pairing options without a matcher were checked as exhaustive's: kept so
    study = load_study(_study(tmp_path, "{video: clip.avi, frames: {every: 2}}",
                              "sfm: {pairing: {block_size: 10}}\n"))
    assert "matcher" not in expand(study)[0].spec.sfm


@pytest.mark.parametrize("dive,key,message", [
    ("{video: clip.avi, path: images}", "sets.dive.video",
     "a set has one source: `video` (a clip) or `path`, not both"),
    ("{video: clip.avi, synthetic: {preset: close_range}}", "sets.dive.video",
     "a set has one source: `video` (a clip) or `synthetic`, not both"),
    ("{video: clip.avi, frames: {every: 100}}", "sets.dive.frames",
     "the selection (every 100 frames) keeps 1 frame of clip.avi; SfM needs two or more"),
    ("{video: clip.avi, frames: {every: 0.5}}", "sets.dive.frames.every",
     "0.5: say `every: 0.5s` (seconds) or `every: 3` (every third frame)"),
    ("{video: clip.avi, frames: {every: 2, count: 5}}", "sets.dive.frames",
     "`every` and `count` both say which frames to sample: give one of them"),
    ("{video: missing.avi}", "sets.dive.video", "no such video file: {tmp}/missing.avi"),
    ("{path: images, frames: {every: 2}}", "sets.dive.frames",
     "`frames` chooses the frames of a `video`; this set has none"),
])
def test_bad_video_sets_give_one_line_naming_the_key(tmp_path, clip, capsys, dive, key, message):
    path = _study(tmp_path, dive)
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert err == f"Error: {path}:3: {key}: {message.format(tmp=tmp_path)}\n"


def test_a_clip_that_does_not_decode_is_named(tmp_path, capsys):
    (tmp_path / "clip.avi").write_bytes(b"RIFF" + bytes(range(256)) * 40)
    path = _study(tmp_path, "{video: clip.avi}")
    assert main(["validate", str(path)]) == 2
    assert capsys.readouterr().err == (
        f"Error: {path}:3: sets.dive.video: {tmp_path / 'clip.avi'}: cannot decode this video "
        f"(OpenCV finds no frame in it)\n")
