"""The housing's ray tracing: Snell's law at one surface, a flat port's projection as the
inverse of its trace, a dome port at its centre of curvature bending nothing."""

import numpy as np
import pytest

from scenes.checkerboard import CameraTruth
from scenes.housing import N_AIR, DomePort, FlatPort, HousedCamera, refract
from scenes.tank_water import N_WATER

UP = np.array([0.0, 0.0, -1.0])   # a surface z = const, its normal facing rays going +z


def _ray(degrees: float) -> np.ndarray:
    angle = np.radians(degrees)
    return np.array([np.sin(angle), 0.0, np.cos(angle)])


def test_snells_law_at_one_surface():
    out = refract(_ray(30.0), UP, N_AIR, N_WATER)
    assert np.linalg.norm(out) == pytest.approx(1.0)
    assert np.degrees(np.arcsin(out[0])) == pytest.approx(np.degrees(np.arcsin(0.5 / N_WATER)))
    assert refract(_ray(0.0), UP, N_AIR, N_WATER) == pytest.approx(_ray(0.0))
    # from water into air beyond the critical angle (48.6°) nothing gets through
    assert np.all(np.isnan(refract(_ray(60.0), UP, N_WATER, N_AIR)))


def test_a_flat_port_bends_rays_by_the_two_media_only():
    """The glass's faces are parallel: outside, sin θ = sin θ_air / n whatever the glass."""
    rays = np.stack([_ray(a) for a in (1.0, 10.0, 25.0)])
    for port in (FlatPort(), FlatPort(glass_m=0.03, n_glass=1.8)):
        _, outside = port.trace(rays, N_WATER)
        assert outside[:, 0] == pytest.approx(rays[:, 0] / N_WATER)
    # near the axis the slope falls by n: the focal length looks n times longer
    _, outside = FlatPort().trace(_ray(0.01)[None], N_WATER)
    assert np.tan(np.radians(0.01)) / (outside[0, 0] / outside[0, 2]) == pytest.approx(N_WATER)


@pytest.mark.parametrize("n_outside", [N_AIR, N_WATER])
def test_a_flat_ports_projection_inverts_its_trace(n_outside):
    rng = np.random.default_rng(0)
    normalised = rng.uniform(-0.4, 0.4, (50, 2))
    directions = np.column_stack([normalised, np.ones(50)])
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    port = FlatPort()
    origins, outside = port.trace(directions, n_outside)
    points = origins + outside * rng.uniform(0.2, 2.0, (50, 1))
    assert port.project(points, n_outside) == pytest.approx(normalised, abs=1e-9)


def test_a_dome_port_at_its_centre_of_curvature_bends_nothing():
    rng = np.random.default_rng(1)
    directions = np.column_stack([rng.uniform(-0.6, 0.6, (50, 2)), np.ones(50)])
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    port = DomePort()
    origins, outside = port.trace(directions, N_WATER)
    assert np.linalg.norm(origins, axis=1) == pytest.approx(port.radius_m + port.glass_m)
    assert outside == pytest.approx(directions, abs=1e-12)


def test_a_housed_camera_projects_where_its_rays_go():
    """The pixel a point projects to is the one whose traced ray reaches it."""
    camera = HousedCamera(CameraTruth(size=(64, 48), focal_px=80.0), FlatPort(), N_WATER)
    origins, directions = camera.sample_rays(1)
    row, col = 7, 51
    point = origins[row, col] + directions[row, col] * 0.8
    assert camera.project(point[None]) == pytest.approx(np.array([[col, row]]), abs=1e-3)
    truth = camera.truth()
    assert truth["paraxial_camera_matrix"][0][0] == pytest.approx(80.0 * N_WATER)
    assert truth["housing"]["port"] == "flat" and truth["housing"]["n_outside"] == N_WATER
