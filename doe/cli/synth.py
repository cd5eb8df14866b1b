"""`doe synth`: generate a synthetic underwater image set with ground truth, or the montage;
with a macro_* preset, a macro focus-stack set."""

from __future__ import annotations

import click

from doe.core.errors import DoeError


@click.command()
@click.argument("out_dir", type=click.Path(file_okay=False))
@click.option("--preset", help="One of the seven reference-study sets, e.g. aerial_sand; or a "
              "macro focus-stack set: macro_coin, macro_figurine; or a stereo tank: "
              "tank_plane, tank_cylinder, tank_amphora, tank_mask; or the tank rig's "
              "checkerboard views: tank_calibration.")
@click.option("--layout", help="aerial, oblique_wall, close_range or far_oblique.")
@click.option("--images", type=int, help="Number of images.")
@click.option("--size", help="Image size WIDTHxHEIGHT, e.g. 1024x768 (montage: per tile).")
@click.option("--turbidity", default="clear", show_default=True, help="clear, T1, T2, T2.5, T3, T3.5 or T4.")
@click.option("--seed", type=int, default=0, show_default=True, help="Seed of scene and noise.")
@click.option("--views", type=int, help="Macro presets: views on the ring; tank_calibration: "
              "board poses [default: 12].")
@click.option("--stack", type=int, help="Macro presets: focus frames per view.")
@click.option("--fnumber", type=float, help="Macro presets: nominal f-number of the lens.")
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=1, show_default=True,
              help="Macro presets: views rendered in parallel.")
@click.option("--clay", default="0", show_default=True,
              help="Tank presets: clay in the water in mg/l, or 'air' (the rig out of water).")
@click.option("--port", type=click.Choice(["flat", "dome"]),
              help="Tank presets: the housings' port [default: flat].")
@click.option("--montage", is_flag=True,
              help="Write OUT_DIR/montage.png: one image per preset and turbidity level.")
def synth(out_dir, preset, layout, images, size, turbidity, seed, montage, views, stack,
          fnumber, jobs, clay, port):
    """Generate a synthetic underwater image set with exact ground truth into OUT_DIR.

    Writes OUT_DIR/images/*.jpg, OUT_DIR/ground_truth/ (a COLMAP text model) and
    OUT_DIR/scene.json. Generating the same set again is skipped. A macro_* preset writes
    focus stacks instead: OUT_DIR/stacks/view_000/slice_00.png… (near → far),
    all_in_focus/, depth/ (metres), ground_truth/ (metres, images named view_000.png).
    A tank_* preset (tank_plane, tank_cylinder, tank_amphora, tank_mask) writes a stereo
    rig's capture: passive/, active/ (the gray-code sequence), depth_*.npy and truth.json.
    --preset tank_calibration writes the tank rig's views of an 11x8 checkerboard of 25 mm
    squares, traced through its ports (--port flat or dome) in water, or in air with
    --clay air: left/, right/ and truth.json, for
    `doe calibrate OUT_DIR --board 11x8 --square 25mm --stereo left right`.
    """
    from pathlib import Path

    import scenes as synthetic

    if montage:
        tile = synthetic.presets.parse_size(size) if size else (320, 240)
        path = synthetic.montage(Path(out_dir) / "montage.png", size=tile, seed=seed)
        click.echo(f"Wrote {path}")
        return
    if preset in synthetic.MACRO_PRESETS:
        _macro(out_dir, preset, views, stack, size, fnumber, seed, jobs)
        return
    if preset == "tank_calibration":
        _tank_calibration(out_dir, size, clay, port, views, seed)
        return
    if preset and preset.startswith("tank_"):
        _tank(out_dir, preset, size, clay, port, seed)
        return
    try:
        path = synthetic.generate_set(out_dir, preset=preset, layout=layout, images=images,
                                      size=size, turbidity=turbidity, seed=seed)
    except ValueError as error:
        raise DoeError(str(error)) from error
    click.echo(f"Wrote {path}")


def _macro(out_dir, preset, views, stack, size, fnumber, seed, jobs) -> None:
    import scenes as synthetic

    try:
        path = synthetic.generate_macro_set(out_dir, preset=preset, views=views, stack=stack,
                                            size=size, fnumber=fnumber, seed=seed, n_jobs=jobs)
    except ValueError as error:
        raise DoeError(str(error)) from error
    click.echo(f"Wrote {path} (focus stacks in {path / 'stacks'})")
    click.echo(f"Scale bar in mm (doe reconstruct --scale): {synthetic.scale_bar(path)}")


def _tank(out_dir, preset, size, clay, port, seed) -> None:
    from scenes.tank import render_tank, tank_spec
    from scenes.tank_files import write_tank_set

    medium = _clay(clay)
    try:
        rig = _rig_spec(size, port)
        capture = render_tank(tank_spec(preset, clay_mg_l=medium, rig=rig, seed=seed))
    except ValueError as error:
        raise DoeError(str(error)) from error
    click.echo(f"Wrote {write_tank_set(out_dir, capture)}")


def _tank_calibration(out_dir, size, clay, port, views, seed) -> None:
    from scenes.tank_calibration import BOARD, VIEWS, write_tank_calibration_set

    in_water = _clay(clay) is not None
    if views is not None and views < 3:
        raise DoeError(f"--views {views}: a calibration needs at least 3 board poses")
    try:
        written = write_tank_calibration_set(out_dir, _rig_spec(size, port), in_water=in_water,
                                             views=views or VIEWS, seed=seed)
    except ValueError as error:
        raise DoeError(str(error)) from error
    cols, rows = BOARD.inner_corners
    click.echo(f"Wrote {written.folder}")
    click.echo(f"Calibrate with: doe calibrate {written.folder} --board {cols}x{rows} "
               f"--square {BOARD.square_m * 1000:g}mm --stereo left right")


def _rig_spec(size, port):
    """The tank rig with --size and --port where given (ValueError on a bad --size)."""
    from scenes.tank_rig import RigSpec

    import scenes as synthetic

    given = {"size": synthetic.presets.parse_size(size)} if size else {}
    return RigSpec(**given, **({"port": port} if port else {}))


def _clay(text) -> float | None:
    """--clay: mg/l, or None for 'air'."""
    if str(text).strip().lower() == "air":
        return None
    try:
        return float(text)
    except ValueError:
        raise DoeError(f"--clay {text!r}: give mg/l or 'air'") from None


@click.command()
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--set", "set_name", help="the macro set (default: the study's first)")
def scalebar(study, set_name):
    """Print a scale bar in millimetres for a synthetic macro set of STUDY.

    Two points of the object, 0.6 half-widths either side of its centre on top of its bounding
    box, projected through the true cameras into two views:
    `doe reconstruct STUDY --scale "$(doe scalebar STUDY --set coin)"` then writes the model's
    metric/ copies in millimetres (the ground truth is in metres).
    """
    import scenes as synthetic

    from ..core.sets import materialize_synthetic
    from ..core.study import load_study

    loaded = load_study(study)
    name = set_name or next(iter(loaded.sets))
    image_set = loaded.sets.get(name)
    if image_set is None or not image_set.is_synthetic or not image_set.is_stack:
        raise DoeError(f"--set: {name!r} is not a synthetic macro set of {study}")
    folder = materialize_synthetic(loaded.output, image_set.synthetic)
    prefix = name if len(loaded.sets) > 1 else None
    try:
        click.echo(synthetic.scale_bar(folder, set_name=prefix))
    except ValueError as error:
        raise DoeError(str(error)) from None


COMMANDS = [synth, scalebar]
