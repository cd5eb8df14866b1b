"""What `doe reconstruct` prints about markers: which were found, the scale their sides give
(mean, SD, every bar's residual) and the control transform's residual at every point; for a
ChArUco board, its corners located and the scale their neighbouring pairs give (every pair's
residual when they are few, else their RMS and the largest)."""

from __future__ import annotations

import math


def markers_text(stages: dict) -> str:
    """'' without a markers stage; else a few lines, each starting on a new line."""
    record = stages.get("markers")
    if not record:
        return ""
    if "board" in record:
        return "".join("\n" + line for line in _board_lines(record))
    located = record["located"]
    others = [f"{i} ({len(images)} image{'s' * (len(images) > 1)})"
              for i, images in sorted(record["seen"].items(), key=lambda kv: int(kv[0]))
              if int(i) not in located]
    lines = [f"markers {record['markers']}: {len(located)} located in the model "
             f"({_ids(located)})" + (f"; seen but not located: {', '.join(others)}"
                                     if others else "")]
    if "scale" in record:
        lines += _scale_lines(record["scale"])
    if "control" in record:
        lines += _control_lines(record["control"], record["gcp"])
    return "".join("\n" + line for line in lines)


def _ids(ids) -> str:
    return ", ".join(str(i) for i in ids) or "none"


def _scale_lines(scale: dict) -> list[str]:
    by_marker: dict[int, list[str]] = {}
    for bar in scale["bars"]:
        by_marker.setdefault(bar["marker"], []).append(f"{1000 * bar['residual_m']:+.2f}")
    residuals = "; ".join(f"{m}: {' '.join(r)}" for m, r in sorted(by_marker.items()))
    return [f"scale from {len(scale['bars'])} marker sides of {scale['size']:g} m: "
            f"×{scale['factor']:.6g} (SD {scale['sd_pct']:.2f} %)",
            f"  side residuals (mm) by marker: {residuals}"]


# a board's pairs listed one by one up to this many; beyond, a summary (a 5x7 board has 38)
LISTED_PAIRS = 16
LARGEST_PAIRS = 3       # the pairs the summary names, the largest residuals first


def _board_lines(record: dict) -> list[str]:
    located, seen = record["located"], record["seen"]
    lines = [f"ChArUco board {record['markers']}: {len(located)} of {len(seen)} corners seen "
             f"located in the model"]
    scale = record["scale"]
    bars = sorted(scale["bars"], key=lambda bar: -abs(bar["residual_m"]))
    lines.append(f"scale from {len(bars)} neighbouring corner pairs of {scale['size']:g} m: "
                 f"×{scale['factor']:.6g} (SD {scale['sd_pct']:.2f} %)")
    if len(bars) <= LISTED_PAIRS:
        listed = ", ".join(_pair(bar) for bar in sorted(bars, key=lambda b: b["corners"]))
        return lines + [f"  pair residuals (mm) by corners: {listed}"]
    rms = math.sqrt(sum(bar["residual_m"] ** 2 for bar in bars) / len(bars))
    largest = ", ".join(_pair(bar) for bar in bars[:LARGEST_PAIRS])
    return lines + [f"  pair residuals (mm): RMS {1000 * rms:.2f}; largest {largest}"]


def _pair(bar: dict) -> str:
    a, b = bar["corners"]
    return f"{a}-{b}: {1000 * bar['residual_m']:+.2f}"


def _decimals(value: float) -> int:
    """Decimals that show `value` (the RMS) to 3 significant digits; the residuals share them,
    so their columns line up in the file's own unit, whatever it is."""
    return max(0, 2 - int(math.floor(math.log10(value)))) if value > 0 else 3


def _control_lines(control: dict, path: str) -> list[str]:
    d = _decimals(control["rms"])
    lines = [f"control points ({path}, {len(control['points'])} markers): scale "
             f"×{control['scale']:.6g}, RMS residual {control['rms']:.{d}f} (the file's units)"]
    for point in control["points"]:
        dx, dy, dz = point["residual"]
        lines.append(f"  marker {point['marker']}: residual ({dx:+.{d}f}, {dy:+.{d}f}, "
                     f"{dz:+.{d}f}), |{point['error']:.{d}f}|")
    return lines
