"""The pictures stage: the final model rendered from three viewpoints into `pictures/`
(`top.png`, `oblique.png`, `front.png`), and each further block's model from the oblique
viewpoint (`block_N.png`), with the photographs' camera centres as red dots.

The textured model (`textured/model.obj` and its atlas) is drawn when this run made one, else
the final mesh in its vertex colours (the dense cloud's, from the original images): a texture
left from an earlier run with another mesh would show a model that is no longer the one
built. Both are in the sparse model's frame, where the cameras are.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from PIL import Image

from .blocks import block_folders
from .render import Surface, render_views
from .stages import atomic_dir
from .textured import TEXTURED, final_mesh
from .viewpoints import standard_views

PICTURES = "pictures"
PICTURES_VERSION = 1   # bump when the pictures change for the same model


def read_surface(folder: Path, textured: bool) -> tuple[Surface, Path]:
    """The model of an output (or block) folder as a Surface, and the file it came from."""
    obj = folder / TEXTURED / "model.obj"
    if textured and obj.is_file():
        import trimesh

        mesh = trimesh.load(obj, process=False)   # process=False: the OBJ's vertex order
        texture = np.asarray(mesh.visual.material.image.convert("RGB"))
        faces = np.asarray(mesh.faces, np.int64)
        return Surface(np.asarray(mesh.vertices, np.float64), faces,
                       corner_uv=np.asarray(mesh.visual.uv, np.float64)[faces],
                       texture=texture), obj
    import open3d as o3d

    path = final_mesh(folder)
    # Open3D reads a PLY mesh twenty times faster than plyfile's list of faces
    mesh = o3d.io.read_triangle_mesh(str(path))
    rgb = (np.rint(255 * np.asarray(mesh.vertex_colors)).astype(np.uint8)
           if mesh.has_vertex_colors() else None)
    return Surface(np.asarray(mesh.vertices, np.float64),
                   np.asarray(mesh.triangles, np.int64), vertex_rgb=rgb), path


def camera_poses(sparse: Path) -> tuple[np.ndarray, np.ndarray]:
    """(centres (n, 3), viewing directions (n, 3)) of the sparse model's registered images."""
    import pycolmap

    centres, directions = [], []
    for image in pycolmap.Reconstruction(sparse).images.values():
        if not image.has_pose:
            continue
        pose = image.cam_from_world()
        rotation = np.asarray(pose.rotation.matrix())
        centres.append(-rotation.T @ np.asarray(pose.translation))
        directions.append(rotation[2])   # the camera's z axis in the world
    return np.reshape(centres, (-1, 3)), np.reshape(directions, (-1, 3))


def _save(picture: np.ndarray, path: Path) -> str:
    Image.fromarray(picture).save(path)
    return path.name


def _rendered(folder: Path, textured: bool, names: tuple[str, ...]):
    """The pictures of one folder's model from the standard views called `names`."""
    surface, source = read_surface(folder, textured)
    centres, directions = camera_poses(folder / "sparse")
    views = [v for v in standard_views(surface.vertices, centres, directions)
             if v.name in names]
    return render_views(surface, views, centres), views, source


def write_pictures(out: Path, textured: bool = False, blocks: bool = True) -> dict:
    """pictures/ of the output folder `out` (and of its blocks' models unless `blocks` is
    False); the stage's record: the model drawn, the files (relative to pictures/), each
    block's file and model, the time taken."""
    out = Path(out)
    start = time.perf_counter()
    with atomic_dir(out / PICTURES) as folder:
        folder.mkdir(parents=True)
        pictures, views, source = _rendered(out, textured, ("top", "oblique", "front"))
        files = [_save(p, folder / f"{v.name}.png") for p, v in zip(pictures, views)]
        drawn = []
        for block in block_folders(out) if blocks else []:
            if not final_mesh(block).is_file():
                continue          # a block without a mesh has nothing to draw
            (picture,), _, block_source = _rendered(block, textured, ("oblique",))
            drawn.append({"name": block.name,
                          "file": _save(picture, folder / f"{block.name}.png"),
                          "model": str(block_source.relative_to(out))})
    return {"model": str(source.relative_to(out)), "size": [views[0].width, views[0].height],
            "files": files, "blocks": drawn,
            "render_s": round(time.perf_counter() - start, 2)}


def recorded_pictures(out_dir: Path, record: dict) -> dict:
    """The pictures a pictures record names that exist inside out_dir/pictures: {"model": the
    file drawn, "views": [(name, path)], "blocks": [(name, path)]}; a name that leads
    elsewhere is left out (the report embeds these files, so a hand-edited record cannot make
    it read another)."""
    folder = (Path(out_dir) / PICTURES).resolve()

    def inside(name) -> Path | None:
        path = (folder / str(name)).resolve()
        return path if path.parent == folder and path.suffix == ".png" and path.is_file() \
            else None

    views = [(Path(name).stem, inside(name)) for name in record.get("files", [])]
    blocks = [(b.get("name", ""), inside(b.get("file", ""))) for b in record.get("blocks", [])]
    return {"model": record.get("model"), "views": [(n, p) for n, p in views if p],
            "blocks": [(n, p) for n, p in blocks if p]}
