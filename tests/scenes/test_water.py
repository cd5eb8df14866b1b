"""The camera's sensor noise: given for a 1280 px wide frame, falling with a smaller frame's width."""

from __future__ import annotations

import numpy as np

from scenes import validate_spec
from scenes.water import NOISE_REFERENCE_WIDTH, expose


def _noise_levels(width: int) -> float:
    """Std, in sRGB levels, of what sensor noise adds to a mid-grey frame `width` px wide (4:3).
    Mid-grey (0.18) needs no exposure gain, so the camera's noise reduction stays off."""
    params = validate_spec({"preset": "aerial_clean", "images": 2, "size": [width, width * 3 // 4],
                            "turbidity": "clear", "seed": 1})
    grey = np.full((width * 3 // 4, width, 3), 0.18, np.float32)
    noisy, _ = expose(grey, params, np.random.default_rng(0))
    clean, _ = expose(grey, {**params, "noise": 0.0}, np.random.default_rng(0))
    return float(np.std(noisy.astype(np.float64) - clean))


def test_noise_falls_in_proportion_to_the_frame_width():
    full, half = _noise_levels(NOISE_REFERENCE_WIDTH), _noise_levels(NOISE_REFERENCE_WIDTH // 2)
    # 0.0137 linear at mid-grey is about 4 sRGB levels; 8-bit rounding adds ~0.3 to both
    assert 3.0 < full < 6.0, full
    assert abs(full / half - 2.0) < 0.15, (full, half)
