"""`doe calibrate`: a camera's (or a stereo rig's) calibration from images of a checkerboard or
a ChArUco board."""

from __future__ import annotations

from pathlib import Path

import click


@click.command()
@click.argument("images", type=click.Path(file_okay=False))
@click.option("--board", required=True,
              help="A checkerboard's inner corners COLSxROWS, e.g. 9x6 (squares: 10x7); or a "
                   "ChArUco board's squares as charuco:COLSxROWS, e.g. charuco:5x7.")
@click.option("--square", required=True, help="Side of one square with its unit: 8mm, 2.5cm, 0.025m.")
@click.option("--marker", help="ChArUco board: side of one marker with its unit, e.g. 22mm.")
@click.option("--dictionary", help="ChArUco board: its markers' cv2.aruco dictionary "
                                   "[default: DICT_4X4_50].")
@click.option("--stereo", nargs=2, metavar="LEFT RIGHT",
              help="A rig: sub-folders of IMAGES (or paths) whose images of the same name "
                   "were taken together.")
@click.option("--channel", type=click.Choice(["R", "G", "B"], case_sensitive=False),
              help="Find the corners in one colour channel (default: the luminance).")
@click.option("--out", type=click.Path(dir_okay=False),
              help="The calibration file to write (default: IMAGES/calibration.yaml).")
def calibrate(images, board, square, marker, dictionary, stereo, channel, out):
    """Calibrate a camera (or, with --stereo, a rig) from images of a board in IMAGES.

    The board is a checkerboard (--board 9x6 --square 8mm) or a ChArUco board
    (--board charuco:5x7 --square 30mm --marker 22mm [--dictionary DICT_4X4_50]), whose views
    may show part of it: a rig's pairs are matched corner by corner (cv2.aruco's ids).
    Prints the RMS reprojection error overall and per image, flags outlier views (error over
    3 × the median view's and over 0.25 px) and writes a calibration file a study's set can
    use as its camera prior: `camera: {calibration: FILE}`. An image without the board (a
    ChArUco board: fewer than 6 of its corners) is named and left out; fewer than 3 views with
    the board is an error. `doe synth OUT --preset tank_calibration` makes views of the tank
    rig to try it on.
    """
    from doe.core import calibration as cal
    from doe.core.calibration_boards import board_from_options
    from doe.core.calibration_file import calibration_record, write_calibration

    spec = board_from_options(board, square, marker, dictionary)
    channel = channel.upper() if channel else None
    folder = Path(images)
    out = Path(out) if out else folder / "calibration.yaml"
    if stereo:
        left, right = (_detect(folder / name, spec, channel) for name in stereo)
        _warn_unpaired(left, right)
        result = cal.calibrate_rig(left, right, spec)
        for name in result.unshared:
            click.echo(f"Warning: {name}: the two cameras share fewer than "
                       f"{cal.MIN_SHARED_CORNERS} corners of the board; left out of the rig",
                       err=True)
        _print_camera("left", result.left)
        _print_camera("right", result.right)
        _print_stereo(result)
    else:
        result = cal.calibrate_camera(_detect(folder, spec, channel), spec)
        _print_camera("camera", result)
    write_calibration(out, calibration_record(result, spec, channel))
    click.echo(f"Wrote {out}")


def _detect(folder: Path, spec, channel):
    from doe.core.calibration import detect_folder

    detection = detect_folder(folder, spec, channel)
    for name in detection.missing:
        click.echo(f"Warning: no {spec.label} found in {folder / name}; left out", err=True)
    return detection


def _warn_unpaired(left, right) -> None:
    for here, there in ((left, right), (right, left)):
        alone = sorted(set(here.corners) - set(there.corners) - set(there.missing))
        if alone:
            click.echo(f"Warning: {len(alone)} image(s) of {here.folder} have no namesake in "
                       f"{there.folder} ({', '.join(alone[:4])}); used for its intrinsics only",
                       err=True)


def _print_camera(label: str, camera) -> None:
    (fx, _, cx), (_, fy, cy), _ = camera.matrix.tolist()
    width, height = camera.image_size
    click.echo(f"{label}: {width}x{height}, fx {fx:.2f} fy {fy:.2f} px, principal point "
               f"({cx:.2f}, {cy:.2f}), distortion (k1 k2 p1 p2 k3) "
               f"{' '.join(f'{k:.5g}' for k in camera.distortion)}")
    click.echo(f"{label}: RMS reprojection error {camera.rms_px:.3f} px over "
               f"{len(camera.view_errors)} views")
    outliers = set(camera.outliers)
    for name, error in camera.view_errors.items():
        click.echo(f"  {name}: {error:.3f} px{'  OUTLIER' if name in outliers else ''}")
    _print_outlier_rule(outliers)


def _print_stereo(result) -> None:
    tx, ty, tz = result.translation
    click.echo(f"rig: baseline {result.baseline_m * 1000:.3f} mm, T ({tx:.5f}, {ty:.5f}, "
               f"{tz:.5f}) m, RMS reprojection error {result.rms_px:.3f} px over "
               f"{len(result.view_errors)} pairs")
    outliers = set(result.outliers)
    for name, (left, right) in result.view_errors.items():
        click.echo(f"  {name}: {left:.3f} / {right:.3f} px"
                   f"{'  OUTLIER' if name in outliers else ''}")
    _print_outlier_rule(outliers)


def _print_outlier_rule(outliers) -> None:
    from doe.core.calibration import OUTLIER_FACTOR, OUTLIER_FLOOR_PX

    if outliers:
        click.echo(f"  {len(outliers)} outlier view(s): error over {OUTLIER_FACTOR:g} × the "
                   f"median and over {OUTLIER_FLOOR_PX:g} px; check or remove them and run again")


COMMANDS = [calibrate]
