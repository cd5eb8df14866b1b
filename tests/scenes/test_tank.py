"""The synthetic tank: the water's calibration to the measured illuminance, the ports, exact
geometry, determinism, what turbidity does to the images, the dark mask that passive stereo
cannot match, and the truth a set's spec rebuilds (small images throughout)."""

import json
from dataclasses import replace

import numpy as np
import pytest

from scenes.tank import TankSpec, render_tank, tank_object_mask, tank_spec, tank_surface
from scenes.tank_files import tank_spec_from_truth, tank_truth, write_tank_set
from scenes.tank_rig import RigSpec, build_rig, effective_focal
from scenes.tank_shapes import Revolution
from scenes.tank_water import (CLAY_MG_L, MEASURED_LUX, N_WATER, Water, clay_fit,
                               illuminance_lux)

TINY = RigSpec(size=(160, 120), projector_size=(64, 48))


def test_the_projector_illuminance_at_1_m_follows_the_tank_measurements():
    # the fitted g(C) = k1 C + k2 C² misses the measured values by at most 9.7 % (at 5 mg/l)
    for clay, measured in zip(CLAY_MG_L, MEASURED_LUX):
        assert illuminance_lux(Water(clay), 1.0) == pytest.approx(measured, rel=0.11)
    assert illuminance_lux(Water(0.0), 1.0) == pytest.approx(96.7, rel=1e-6)
    falling = [illuminance_lux(Water(c), 1.0) for c in CLAY_MG_L]
    assert all(a > b for a, b in zip(falling, falling[1:]))
    assert min(clay_fit()) >= 0


def test_the_rendered_illuminance_is_the_calibrated_one():
    """Lux on the plane from the renderer, against the model at each pixel's distance and
    incidence: the renderer applies the calibrated water, not a copy of it."""
    for clay in (0.0, 15.0):
        capture = render_tank(TankSpec(object="plane", clay_mg_l=clay, rig=TINY, active=False))
        rig, mask = capture.rig, capture.object_mask & (capture.projector_lux > 0)
        rows, cols = np.nonzero(mask)
        rays = np.c_[cols, rows, np.ones(len(rows))] @ np.linalg.inv(rig.left.K).T
        points = rays * capture.depth[0][rows, cols][:, None]
        to_projector = rig.projector.centre - points
        distance = np.linalg.norm(to_projector, axis=1)
        normal = capture.surface.R @ np.array([0.0, 0.0, 1.0])
        cos = to_projector @ normal / distance
        expected = np.array([illuminance_lux(Water(clay), d) for d in distance[::7]]) * cos[::7]
        rendered = capture.projector_lux[rows, cols][::7]
        assert np.median(np.abs(rendered / expected - 1)) < 0.01


def test_a_flat_port_lengthens_the_focal_length_by_the_water_index_a_dome_keeps_it():
    air = build_rig(RigSpec(port="flat"), in_water=False).left.K[0, 0]
    flat = build_rig(RigSpec(port="flat"), in_water=True).left.K[0, 0]
    dome = build_rig(RigSpec(port="dome"), in_water=True).left.K[0, 0]
    assert flat / air == pytest.approx(N_WATER, abs=1e-9) and 1.32 < flat / air < 1.34
    assert dome / air == pytest.approx(1.0)
    with pytest.raises(ValueError, match="port: 'hemisphere' is not one of flat, dome"):
        effective_focal(1000.0, "hemisphere", True)


def test_the_images_show_the_flat_ports_magnification():
    """The plane's width in the left image grows by about the water's index behind a flat port
    and stays behind a dome port."""
    def width(clay, port):
        spec = TankSpec(object="plane", clay_mg_l=clay, active=False,
                        rig=RigSpec(size=(320, 240), projector_size=(64, 48), port=port))
        columns = np.nonzero(render_tank(spec).object_mask.any(axis=0))[0]
        return columns[-1] - columns[0] + 1

    air = width(None, "flat")
    assert width(0.0, "flat") / air == pytest.approx(N_WATER, abs=0.02)
    assert width(0.0, "dome") / air == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("name", ["cylinder", "amphora", "mask"])
def test_depth_maps_lie_on_the_exact_surface(name):
    capture = render_tank(TankSpec(object=name, clay_mg_l=None, rig=TINY, active=False))
    for camera, depth in zip((capture.rig.left, capture.rig.right), capture.depth):
        rows, cols = np.nonzero(np.isfinite(depth))
        assert len(rows) > 500
        rays = np.c_[cols, rows, np.ones(len(rows))] @ np.linalg.inv(camera.K).T
        points = (rays * depth[rows, cols][:, None] - camera.t) @ camera.R   # camera → rig
        assert np.abs(capture.surface.signed_distance(points)).max() < 1e-6


def test_the_march_finds_what_the_closed_form_finds():
    closed = Revolution((-0.2, 0.2), (0.15, 0.15))
    marched = Revolution((-0.2, 0.0, 0.2), (0.15, 0.15 + 1e-12, 0.15))   # not a cylinder
    assert closed.is_cylinder and not marched.is_cylinder
    rng = np.random.default_rng(3)
    dirs = np.c_[rng.uniform(-0.25, 0.25, (4000, 2)), -np.ones(4000)]
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    origin = np.array([0.02, 0.01, 1.0])
    s_closed, _, _ = closed.intersect(origin, dirs)
    s_marched, _, _ = marched.intersect(origin, dirs)
    hit = np.isfinite(s_closed)
    assert 1000 < hit.sum() < 4000
    assert np.array_equal(hit, np.isfinite(s_marched))
    assert np.abs(s_closed[hit] - s_marched[hit]).max() < 1e-9


def test_the_same_seed_gives_the_same_images_another_seed_others():
    def shot(seed):
        return render_tank(TankSpec(object="amphora", rig=TINY, seed=seed)).active[0]
    first = shot(4)
    assert np.array_equal(first, shot(4))
    assert not np.array_equal(first, shot(5))


def test_clay_veils_the_pattern():
    """The black frame on the object (backscatter and scattered light) rises against the white
    one as clay is added, and the water off the object glows under the projector."""
    def frames(clay):
        capture = render_tank(TankSpec(object="plane", clay_mg_l=clay, rig=TINY))
        white, black = (frame[..., 1].astype(float) for frame in capture.active[0][:2])
        mask = capture.object_mask
        return np.median(black[mask]) / np.median(white[mask]), np.median(white[~mask])

    clear, turbid = frames(0.0), frames(15.0)
    assert turbid[0] > 2 * clear[0]
    assert turbid[1] > 20 * max(clear[1], 1.0)


def test_bad_specs_name_the_key():
    with pytest.raises(ValueError,
                       match="object: 'vase' is not one of plane, cylinder, amphora, mask"):
        TankSpec(object="vase")
    with pytest.raises(ValueError, match="clay_mg_l: -5"):
        Water(-5)
    with pytest.raises(ValueError, match="preset: 'tank_x' is not one of tank_plane"):
        tank_spec("tank_x")


def test_doe_synth_writes_a_tank_set(tmp_path, capsys):
    from doe.cli import main

    out = tmp_path / "tank"
    assert main(["synth", str(out), "--preset", "tank_cylinder", "--size", "160x120",
                 "--clay", "air"]) == 0
    truth = json.loads((out / "truth.json").read_text())
    assert truth["medium"] == "air" and truth["object"]["name"] == "cylinder"
    assert len(list((out / "active").glob("left_*.png"))) == len(truth["patterns"]) == 18
    assert (out / "passive" / "right.png").is_file() and (out / "depth_left.npy").is_file()
    # what a study's stereo run of the set rebuilds from truth.json alone
    mask = tank_object_mask(tank_spec_from_truth(truth))
    assert np.array_equal(mask, np.isfinite(np.load(out / "depth_left.npy")))
    assert main(["synth", str(tmp_path / "bad"), "--preset", "tank_plane",
                 "--clay", "mud"]) == 1
    assert capsys.readouterr().err.strip().endswith("Error: --clay 'mud': give mg/l or 'air'")
    assert not (tmp_path / "bad").exists()


def test_the_dark_mask_defeats_passive_matching_not_active():
    """In clear water at 320x240 (seed 0) the gray code covers the mask as it would any object
    (measured: 84 points per 100 px, 80 % coverage, error 0.005 ± 0.095 mm) while SGBM finds
    a quarter of the amphora's density on it (20 against 79 per 100 px; 18-23 against 74-79
    over seeds 0-3) and what it keeps is wrong by centimetres (SD 29 mm against 2.1; at least
    3.9 mm against 1.0 over those seeds). Coverage is no test of that: the scattered wrong
    matches still reach 62 % of the 8-pixel cells (72 % on the amphora)."""
    from stereo.active import active_cloud
    from stereo.passive import passive_cloud
    from stereo.responses import stereo_responses
    from stereo.rig import StereoCalibration, rectify

    def responses(capture, technique):
        rig = capture.rig
        rect = rectify(StereoCalibration(rig.left.K, np.zeros(5), rig.right.K, np.zeros(5),
                                         rig.right.R, rig.right.t, rig.left.size))
        points = (active_cloud(*capture.active, rect, rig.projector.size[0])
                  if technique == "active" else passive_cloud(*capture.passive, rect))
        return stereo_responses(points, capture.surface, capture.object_mask, rig.left.K)

    rig = RigSpec(size=(320, 240))
    mask = render_tank(TankSpec(object="mask", clay_mg_l=0.0, rig=rig))
    amphora = render_tank(TankSpec(object="amphora", clay_mg_l=0.0, rig=rig, active=False))
    active, passive = responses(mask, "active"), responses(mask, "passive")
    textured = responses(amphora, "passive")
    assert active.coverage_pct > 60 and active.points_per_100px > 50
    assert abs(active.error_mean_mm) < 0.1 and active.error_sd_mm < 0.3
    assert passive.points_per_100px < 0.5 * textured.points_per_100px
    assert passive.points_per_100px < 0.5 * active.points_per_100px
    assert passive.error_sd_mm > 3 * textured.error_sd_mm


SMALL = TankSpec(object="mask", clay_mg_l=5.0, ambient_lux=30.0, noise=0.5,
                 passive_projector=True, active=False, samples=1, seed=7,
                 rig=RigSpec(size=(160, 120), projector_size=(64, 48), port="dome",
                             baseline_m=0.6))


@pytest.fixture(scope="module")
def small_capture():
    return render_tank(SMALL)


def test_truth_json_gives_back_the_spec_and_the_spec_the_truth(small_capture):
    truth = json.loads(json.dumps(tank_truth(small_capture)))
    spec = tank_spec_from_truth(truth)
    assert spec == SMALL
    surface = tank_surface(spec)
    assert surface.shape == small_capture.surface.shape
    assert np.array_equal(surface.R, small_capture.surface.R)
    assert np.array_equal(surface.t, small_capture.surface.t)
    assert np.array_equal(surface.texture, small_capture.surface.texture)
    assert np.array_equal(tank_object_mask(spec), small_capture.object_mask)
    del truth["spec"]["rig"]
    with pytest.raises(ValueError, match="truth.json: spec has no 'rig'"):
        tank_spec_from_truth(truth)
    truth["spec"]["rig"] = {**json.loads(json.dumps(tank_truth(small_capture)))["spec"]["rig"],
                            "lens": "35mm"}
    with pytest.raises(ValueError, match="truth.json: spec.rig has an unknown 'lens'"):
        tank_spec_from_truth(truth)


def test_without_the_sequences_only_the_white_pattern_is_made(monkeypatch):
    """active=False renders the same passive pair as a full capture, making at most the one
    pattern the pair uses (the white, for the projector-lit pair) and no beam in the water
    when the projector stays off."""
    import scenes.tank as tank

    made = {"tables": 0, "beams": 0}

    def counting(name, function):
        def wrapped(*args, **kwargs):
            made[name] += 1
            return function(*args, **kwargs)
        return wrapped

    monkeypatch.setattr(tank, "pattern_tables", counting("tables", tank.pattern_tables))
    monkeypatch.setattr(tank, "beam_samples", counting("beams", tank.beam_samples))
    spec = TankSpec(object="plane", clay_mg_l=5.0, rig=TINY, samples=1, active=False)
    alone = render_tank(spec)
    assert made == {"tables": 0, "beams": 0}
    render_tank(replace(spec, passive_projector=True))
    assert made == {"tables": 1, "beams": 2}
    made.update(tables=0, beams=0)
    full = render_tank(replace(spec, active=True))
    assert made == {"tables": len(full.pattern_names), "beams": 2}
    assert all(np.array_equal(a, b) for a, b in zip(alone.passive, full.passive))
    assert alone.active[0].shape == (0, 120, 160, 3)


def test_a_failed_image_write_is_an_error_and_leaves_no_set(small_capture, tmp_path,
                                                           monkeypatch):
    import doe.core.images as images
    from doe.core.errors import ImageError

    monkeypatch.setattr(images.cv2, "imencode", lambda *args, **kwargs: (False, None))
    with pytest.raises(ImageError, match="left.png: cannot encode"):
        write_tank_set(tmp_path / "set", small_capture)
    assert not (tmp_path / "set").exists()


@pytest.mark.parametrize("name", ["plane", "cylinder", "amphora", "mask"])
def test_the_unpainted_surface_is_the_same_surface(name):
    spec = TankSpec(object=name)
    painted, bare = tank_surface(spec), tank_surface(spec, painted=False)
    points = painted.t + np.random.default_rng(0).normal(0, 0.1, (200, 3))
    assert np.array_equal(painted.signed_distance(points), bare.signed_distance(points))
    assert bare.texture.shape == (1, 1, 3) and painted.texture.size > 1000
