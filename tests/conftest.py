"""Shared fixtures: tiny image folders made in code, and the location of ../shared."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"
SUBVO = SHARED / "data" / "subvo-pool" / "images"


def write_images(folder: Path, count: int = 3, size=(32, 24), seed: int = 0) -> Path:
    """Write `count` small random-texture PNGs into `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    for index in range(count):
        image = rng.integers(0, 256, (size[1], size[0], 3), dtype=np.uint8)
        cv2.imwrite(str(folder / f"img_{index:02d}.png"), image)
    return folder


@pytest.fixture
def image_folder(tmp_path) -> Path:
    return write_images(tmp_path / "images")


@pytest.fixture
def subvo_images() -> Path:
    if not SUBVO.is_dir():
        pytest.skip(f"real underwater frames not available: {SUBVO} is absent "
                    "(it ships beside the repository in ../shared, not with it)")
    return SUBVO


@pytest.fixture(autouse=True, scope="session")
def report_cache_folder(tmp_path_factory):
    """`doe report` reuses fits from the user's cache folder; the tests use one of their own,
    so they neither read nor fill the user's."""
    import os

    folder = tmp_path_factory.mktemp("report-cache")
    previous = os.environ.get("DOE_CACHE_DIR")
    os.environ["DOE_CACHE_DIR"] = str(folder)
    yield folder
    if previous is None:
        os.environ.pop("DOE_CACHE_DIR", None)
    else:
        os.environ["DOE_CACHE_DIR"] = previous
