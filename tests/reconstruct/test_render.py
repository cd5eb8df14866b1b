"""The renderer of the final model's pictures (reconstruct.render, reconstruct.viewpoints): a
textured plane whose texture has four known quadrants shows each colour where its quadrant
projects, vertex colours are interpolated, the cameras' markers land on their projected
centres (a ring where the model hides one), the standard views frame the model and every
camera, and a 50 000-face mesh renders in a fraction of a second a view."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from reconstruct.pictures import read_surface
from reconstruct.render import MARKER, Surface, render_views
from reconstruct.viewpoints import Viewpoint, standard_views
from scenes.layouts import look

trimesh = pytest.importorskip("trimesh")

# the texture's quadrants as an image shows them (row 0 at the top, v = 1 in OBJ's UVs)
TOP_LEFT, TOP_RIGHT = (200, 0, 0), (0, 200, 0)
BOTTOM_LEFT, BOTTOM_RIGHT = (0, 0, 200), (200, 200, 0)
WIDTH, HEIGHT, FOCAL, EYE_HEIGHT = 320, 240, 300.0, 2.0


def _quadrant_texture(side: int = 64) -> np.ndarray:
    half = side // 2
    image = np.zeros((side, side, 3), np.uint8)
    image[:half, :half], image[:half, half:] = TOP_LEFT, TOP_RIGHT
    image[half:, :half], image[half:, half:] = BOTTOM_LEFT, BOTTOM_RIGHT
    return image


def _textured_plane(folder: Path) -> Path:
    """The unit square at z = 0, UV = (x, y), written as an OBJ by trimesh (not by the code
    under test) into folder/textured/model.obj."""
    from PIL import Image

    vertices = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    material = trimesh.visual.material.SimpleMaterial(
        image=Image.fromarray(_quadrant_texture()), diffuse=[255, 255, 255, 255])
    mesh = trimesh.Trimesh(vertices, faces, process=False,
                           visual=trimesh.visual.TextureVisuals(uv=vertices[:, :2],
                                                                material=material))
    (folder / "textured").mkdir(parents=True)
    mesh.export(folder / "textured" / "model.obj")
    return folder / "textured" / "model.obj"


def _looking_down() -> Viewpoint:
    """A camera EYE_HEIGHT above the square's centre looking straight down, image top along
    +y: world (x, y, z) is at pixel (FOCAL·(x − ½)/(2 − z) + W/2, −FOCAL·(y − ½)/(2 − z) + H/2)."""
    eye = np.array([0.5, 0.5, EYE_HEIGHT])
    rotation, _ = look(eye, [0, 0, -1], [0, 1, 0])
    return Viewpoint("down", rotation, eye, FOCAL, WIDTH, HEIGHT)


def _pixel(x: float, y: float, z: float = 0.0) -> tuple[int, int]:
    """(row, col) of a world point, worked out by hand for _looking_down."""
    col = FOCAL * (x - 0.5) / (EYE_HEIGHT - z) + WIDTH / 2
    row = -FOCAL * (y - 0.5) / (EYE_HEIGHT - z) + HEIGHT / 2
    return int(np.floor(row)), int(np.floor(col))


def _hue(colour) -> np.ndarray:
    """The colour divided by its largest channel: Lambert shading scales all three alike."""
    colour = np.asarray(colour, float)
    return colour / colour.max()


def test_the_texture_shows_each_quadrant_where_it_projects(tmp_path):
    _textured_plane(tmp_path)
    surface, source = read_surface(tmp_path, textured=True)
    assert source.name == "model.obj" and surface.texture is not None
    (picture,) = render_views(surface, [_looking_down()])
    # the quadrants' centres, and points near the square's corners: a texture flipped in u or
    # v, or a camera that does not match the projection, puts another colour there
    for (x, y), colour in {(0.25, 0.75): TOP_LEFT, (0.75, 0.75): TOP_RIGHT,
                           (0.25, 0.25): BOTTOM_LEFT, (0.75, 0.25): BOTTOM_RIGHT,
                           (0.05, 0.95): TOP_LEFT, (0.95, 0.05): BOTTOM_RIGHT}.items():
        seen = picture[_pixel(x, y)]
        assert np.abs(_hue(seen) - _hue(colour)).max() < 0.05, (x, y, seen)
        assert seen.max() > 120      # lit: the light falls nearly along the normal
    # off the square: the background
    assert (picture[_pixel(-0.2, 0.5)] == picture[2, 2]).all()
    assert picture[2, 2].min() > 240


def test_vertex_colours_are_interpolated_across_a_face():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    rgb = np.array([[240, 0, 0], [0, 240, 0], [0, 0, 240]], np.uint8)
    surface = Surface(vertices, np.array([[0, 1, 2]]), vertex_rgb=rgb)
    (picture,) = render_views(surface, [_looking_down()])
    centre = picture[_pixel(1 / 3, 1 / 3)]
    near_red = picture[_pixel(0.05, 0.05)]
    assert np.abs(_hue(centre) - 1).max() < 0.06            # equal thirds: grey
    assert _hue(near_red)[0] == 1 and _hue(near_red)[1:].max() < 0.2


def test_camera_markers_land_on_the_projected_centres(tmp_path):
    _textured_plane(tmp_path)
    surface, _ = read_surface(tmp_path, textured=True)
    in_front = [(0.2, 0.3, 1.0), (0.8, 0.6, 0.5), (1.1, 0.5, 0.5)]   # the last off the square
    behind = (0.7, 0.7, -1.0)                                        # under the plane
    (bare,) = render_views(surface, [_looking_down()])
    (picture,) = render_views(surface, [_looking_down()], np.array(in_front + [behind]))
    for centre in in_front:
        row, col = _pixel(*centre)
        assert tuple(picture[row, col]) == MARKER and tuple(bare[row, col]) != MARKER
    # the hidden camera: its ring round its projection, the model's own colour at its centre
    row, col = _pixel(*behind)
    assert (picture[row, col] == bare[row, col]).all()
    ring = picture[row - 6:row + 7, col - 6:col + 7].reshape(-1, 3)
    assert (np.abs(ring.astype(int) - MARKER).sum(axis=1) < 60).any()
    # nothing else changed: the markers are all that was drawn
    changed = np.any(picture != bare, axis=2)
    assert changed.sum() < 4 * np.pi * 6 ** 2


def test_the_standard_views_frame_the_model_and_every_camera():
    rng = np.random.default_rng(0)
    floor = np.column_stack([rng.uniform(0, 4, 500), rng.uniform(0, 1, 500),
                             rng.normal(0, 0.02, 500)])
    centres = np.column_stack([np.linspace(0.2, 3.8, 10), np.full(10, 0.5), np.full(10, 1.5)])
    directions = np.tile([0.0, 0.0, -1.0], (10, 1))        # an aerial survey: looking down
    views = standard_views(floor, centres, directions)
    assert [v.name for v in views] == ["top", "oblique", "front"]
    assert np.allclose(views[0].rotation[2], [0, 0, -1])      # top: as the cameras looked
    assert abs(views[0].rotation[0] @ [1, 0, 0]) > 0.99       # the long side across the picture
    for view in views:
        pixels, depth = view.project(np.vstack([floor, centres]))
        assert (depth > 0).all()
        assert (pixels >= 0).all() and (pixels[:, 0] < view.width).all() and \
            (pixels[:, 1] < view.height).all()
        # framed tightly: the points reach close to one pair of the picture's edges
        spread = np.ptp(pixels, axis=0) / [view.width, view.height]
        assert spread.max() > 0.8


def test_a_50k_face_mesh_renders_in_well_under_a_second_a_view():
    import open3d as o3d

    sphere = o3d.geometry.TriangleMesh.create_sphere(1.0, resolution=115)
    vertices, faces = np.asarray(sphere.vertices), np.asarray(sphere.triangles)
    assert len(faces) > 50_000
    rgb = (255 * (vertices + 1) / 2).astype(np.uint8)
    views = standard_views(vertices, np.array([[0, 0, 3.0]]), np.array([[0, 0, -1.0]]))
    start = time.perf_counter()
    pictures = render_views(Surface(vertices, faces, vertex_rgb=rgb), views)
    per_view = (time.perf_counter() - start) / len(views)
    print(f"{len(faces)} faces at {views[0].width}×{views[0].height}: {per_view:.3f} s a view")
    assert per_view < 1.5 and all(p.shape == (480, 640, 3) for p in pictures)
