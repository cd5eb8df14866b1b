"""WB: white balance from a grey card, on images rendered under a known illuminant."""

from __future__ import annotations

import numpy as np
import pytest

from enhancement import get_method
from enhancement.methods.greycard import linear_to_srgb, srgb_to_linear

CAST = np.array([1.25, 1.0, 0.72])  # a warm illuminant: red up, blue down, in linear light
CARD = [40, 30, 24, 18]             # x, y, w, h of the 18 % grey card
PATCH = (slice(70, 90), slice(100, 140))  # a second neutral surface, 50 % grey


def _scene(seed: int = 0, blue: float = 1.0) -> np.ndarray:
    """Linear reflectances of a textured scene (100×160; its blues scaled by `blue`) with two
    neutral patches."""
    rng = np.random.default_rng(seed)
    scene = rng.uniform(0.05, 0.7, (100, 160, 3)) * [1.0, 1.0, blue]
    x, y, w, h = CARD
    scene[y:y + h, x:x + w] = 0.18
    scene[PATCH] = 0.5
    return scene


def _photograph(scene: np.ndarray) -> np.ndarray:
    """The scene under CAST, sRGB-encoded to 16 bits as a camera's developed file."""
    return np.round(linear_to_srgb(scene * CAST) * 65535).astype(np.uint16)


def _linear_means(image: np.ndarray, rows, cols) -> np.ndarray:
    return srgb_to_linear(image[rows, cols]).reshape(-1, 3).mean(axis=0)


def test_a_grey_card_under_a_known_cast_comes_out_neutral_within_one_percent():
    photo = _photograph(_scene())
    x, y, w, h = CARD
    before = _linear_means(photo / 65535, slice(y, y + h), slice(x, x + w))
    assert before.max() / before.min() > 1.6  # the cast is there
    out = get_method("WB").apply(photo, {"box": CARD}, reference=photo)
    card = _linear_means(out, slice(y, y + h), slice(x, x + w))
    np.testing.assert_allclose(card / card.mean(), 1.0, rtol=0.01)
    # every surface under the same light is corrected with it: the other neutral patch too
    patch = _linear_means(out, *PATCH)
    np.testing.assert_allclose(patch / patch.mean(), 1.0, rtol=0.01)


def test_the_card_in_another_image_of_the_set_balances_this_one():
    card_photo, other = _photograph(_scene(1)), _photograph(_scene(2))
    out = get_method("WB").apply(other, {"box": CARD}, reference=card_photo)
    patch = _linear_means(out, *PATCH)
    np.testing.assert_allclose(patch / patch.mean(), 1.0, rtol=0.01)


def test_gray_world_on_the_same_photograph_misses_what_the_card_measures():
    """The scene's colours do not average to grey, so GW leaves a cast on the neutral patch
    that the card removes (why a measured reference beats a guessed one)."""
    photo = _photograph(_scene(blue=0.4))  # poor in blue: gray-world takes it for the light
    patch_gw = _linear_means(get_method("GW").apply(photo, {}), *PATCH)
    patch_wb = _linear_means(get_method("WB").apply(photo, {"box": CARD}, reference=photo),
                             *PATCH)
    assert np.ptp(patch_gw / patch_gw.mean()) > 0.05 > 0.01 > np.ptp(patch_wb / patch_wb.mean())


@pytest.mark.parametrize("box", [[150, 90, 20, 20], [-1, 0, 5, 5], [0, 0, 0, 4]])
def test_a_box_outside_the_reference_image_is_an_error_naming_it(box):
    photo = _photograph(_scene())
    with pytest.raises(ValueError, match=r"^box: .* lies outside the reference image"):
        get_method("WB").apply(photo, {"box": box}, reference=photo)


def _card_study(tmp_path, box) -> object:
    import cv2

    from scenes import generate_set

    generated = generate_set(tmp_path / "gen", preset="aerial_clean", images=6,
                             size="480x360", turbidity="clear", seed=1)
    (tmp_path / "photos").mkdir(exist_ok=True)
    for i, path in enumerate(sorted((generated / "images").iterdir())):
        image = cv2.imread(str(path))
        if i == 0:  # the card, photographed in the first frame under the same water
            image[20:60, 20:80] = (110, 120, 90)
        cv2.imwrite(str(tmp_path / "photos" / path.name), image)
    (tmp_path / "s.yaml").write_text(
        "name: card\nsets: {s: {path: photos}}\n"
        f"factors: {{EN: [OR, {{WB: {{box: {box}}}}}]}}\n")
    return tmp_path / "s.yaml"


def test_a_study_balances_its_set_with_the_card_of_its_first_image(tmp_path):
    from doe.core.grid import expand
    from doe.core.study import load_study
    from runners.store import study_table
    from runners.study_runner import run_study

    study = load_study(_card_study(tmp_path, [20, 20, 60, 40]))
    run_study(study, jobs=2)
    rows = study_table(study, expand(study)).set_index("EN")
    assert (rows["status"] == "ok").all()
    other = load_study(_card_study(tmp_path / "other", [22, 20, 60, 40]))
    assert {r.run_id for r in expand(other)} & {r.run_id for r in expand(study)} == \
        {rows.loc["OR", "run_id"]}  # the box is part of the WB run's id, not of OR's


def test_a_box_outside_the_cards_image_is_one_error_before_any_run(tmp_path, capsys):
    from doe.cli import main

    path = _card_study(tmp_path, [450, 20, 60, 40])
    assert main(["validate", str(path)]) != 0
    err = capsys.readouterr().err.strip()
    assert "factors.EN.levels.WB.box: [450, 20, 60, 40] is not a box" in err
    assert "inside" in err and "(480×360 px)" in err and len(err.splitlines()) == 1
