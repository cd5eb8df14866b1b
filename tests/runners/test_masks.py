"""A folder set with masks: the masked-out part of every image gives no features (pycolmap reads
the run's masks), masks enter the run ids, and bad mask folders are one error each."""

from __future__ import annotations

import shutil

import cv2
import numpy as np
import pycolmap
import pytest

from doe.cli import main
from doe.core.grid import expand
from doe.core.study import load_study
from runners.store import study_table
from runners.study_runner import run_study
from scenes import generate_set


@pytest.fixture(scope="module")
def photos(tmp_path_factory):
    folder = tmp_path_factory.mktemp("masked")
    generated = generate_set(folder / "gen", preset="aerial_clean", images=6, size="480x360",
                             turbidity="clear", seed=1)
    shutil.copytree(generated / "images", folder / "photos")
    (folder / "masks").mkdir()
    for path in sorted((folder / "photos").iterdir()):
        mask = np.zeros((360, 480), np.uint8)
        mask[:, 240:] = 255  # keep the right half
        cv2.imwrite(str(folder / "masks" / (path.stem + ".png")), mask)
    return folder


def _study(folder, masks: str | None = "masks", pyr: str = "[0, 1]") -> str:
    text = "name: masked\nsets: {s: {path: photos" + (f", masks: {masks}" if masks else "") + \
        "}}\n" + f"factors: {{EN: [OR], PYR: {pyr}}}\n"
    path = folder / "s.yaml"
    path.write_text(text)
    return str(path)


def _keypoint_xs(database) -> np.ndarray:
    db = pycolmap.Database.open(database)
    try:
        return np.concatenate([db.read_keypoints(image.image_id)[:, 0]
                               for image in db.read_all_images()])
    finally:
        db.close()


def test_masked_out_regions_yield_no_keypoints(photos, tmp_path):
    from runners.steps.sfm import CameraPrior, run_sfm

    study = load_study(_study(photos))
    runs = expand(study)
    assert len(runs) == 2
    run_study(study, jobs=2)
    rows = study_table(study, runs).set_index("PYR")
    assert rows["status"].isin(["ok", "no-model"]).all()  # a model is not what is tested
    # the run's masks, as it wrote them, give the same features again in a fresh extraction
    for pyr, width in (("0", 480), ("1", 240)):
        run_dir = study.output / "runs" / rows.loc[pyr, "run_id"]
        masks = sorted((run_dir / "masks").iterdir())
        assert len(masks) == 6 and cv2.imread(str(masks[0]), 0).shape[1] == width
        (tmp_path / pyr).mkdir()
        outcome = run_sfm(run_dir / "images", tmp_path / pyr, image_names=sorted(
            p.name for p in (run_dir / "images").iterdir()), camera=CameraPrior(
            "SIMPLE_RADIAL", None), sfm={}, seed=0, mask_dir=run_dir / "masks")
        xs = _keypoint_xs(outcome.database)
        assert len(xs) > 500 and xs.min() >= width / 2 - 1  # nothing on the masked left half


def test_masks_are_part_of_the_run_ids(photos):
    masked = {r.run_id for r in expand(load_study(_study(photos)))}
    plain = {r.run_id for r in expand(load_study(_study(photos, masks=None)))}
    assert not masked & plain


def test_a_missing_mask_and_a_mask_of_another_size_are_one_error_each(photos, tmp_path,
                                                                      capsys):
    shutil.copytree(photos / "photos", tmp_path / "photos")
    shutil.copytree(photos / "masks", tmp_path / "masks")
    first = sorted((tmp_path / "masks").iterdir())[0]
    first.unlink()
    assert main(["validate", _study(tmp_path)]) != 0
    err = capsys.readouterr().err.strip()
    assert "sets.s.masks: 1 images have no mask in" in err and first.stem in err
    cv2.imwrite(str(first), np.zeros((100, 100), np.uint8))
    assert main(["validate", _study(tmp_path)]) != 0
    err = capsys.readouterr().err.strip()
    assert f"mask {first.name} is 100×100 px but image" in err and "480×360" in err
    assert len(err.splitlines()) == 1


def test_the_final_model_uses_the_masks_too(photos):
    """`doe reconstruct` hands the masks to its SfM as the runs do: no 3D point is seen in
    the masked half of any image."""
    from reconstruct import Options, reconstruct

    study = load_study(_study(photos))
    result = reconstruct(study, Options(config="EN=OR,PYR=0", dense="none"))
    model = pycolmap.Reconstruction(f"{result['out_dir']}/sparse")
    xs = [point.xy[0] for image in model.images.values() if image.has_pose
          for point in image.points2D if point.has_point3D()]
    assert model.num_reg_images() >= 3 and len(xs) > 100 and min(xs) >= 240 - 1
