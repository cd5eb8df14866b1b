"""`doe reconstruct`: the final sparse and dense model with the chosen configuration."""

from __future__ import annotations

import sys
from pathlib import Path

import click

from ..core.schema import POISSON_DEPTH
from .against_text import against_option, against_text
from .cleaning_text import cleaning_options, cleaning_text
from .control_text import markers_text
from .texture_text import texture_options, texture_text


@click.command()
@click.argument("study", type=click.Path(dir_okay=False))
@click.option("--config", "config", default=None,
              help='levels to use, e.g. "EN=HIST,PYR=2,CH=RGB" (default: the study\'s '
                   "reconstruction.config, normally the best.json of `doe report`)")
@click.option("--best", "best_file", type=click.Path(dir_okay=False), default=None,
              help="a best.json written by `doe report` (default: OUTPUT/report/best.json; "
                   "give it when the report was written elsewhere with --out)")
@click.option("--sets", default=None, help='"all" or a comma-separated list of set names')
@click.option("--dense", type=click.Choice(["auto", "patchmatch", "cpu", "none"]), default=None,
              help="dense method; auto: PatchMatch with CUDA, else CPU stereo (SGBM)")
@click.option("--mesh/--no-mesh", default=None, help="Poisson mesh of the dense cloud")
@click.option("--trim", default="auto", show_default=True,
              help="auto: keep the faces within a few point spacings of the dense cloud; a "
                   "number: COLMAP's Poisson density trim (0 keeps every face)")
@click.option("--blocks", type=click.Choice(["all", "largest"]), default="all",
              show_default=True, help="when SfM splits the images into blocks: a dense model "
                                      "(and mesh) of every block, or of the largest only")
@click.option("--mesh-depth", type=click.IntRange(min=5, max=14), default=POISSON_DEPTH,
              show_default=True,
              help="Poisson octree depth (detail vs time)")
@click.option("--scale", default=None,
              help='scale bar "IMG1:x,y IMG2:x,y=DIST" in original-image pixels; an end '
                   'seen in several images: "A:x,y+B:x,y"')
@click.option("--markers", default=None,
              help='markers in the images, "DICT:SIZE" (e.g. 4x4_50:0.10m, apriltag_36h11:15cm): '
                   "each side of each marker is a scale bar for metric/; DICT alone with --gcp. "
                   'Or a ChArUco board, "charuco:COLSxROWS:SQUARE[:MARKER[:DICT]]" (e.g. '
                   "charuco:5x7:30mm; MARKER 3/4 of SQUARE, DICT 4x4_50 unless given): every two "
                   "neighbouring corners are a scale bar; no --gcp with a board")
@click.option("--gcp", type=click.Path(dir_okay=False), default=None,
              help="CSV of marker id,x,y,z (marker centres in your frame): copies of the model "
                   "in that frame in gcp/, with each point's residual")
@cleaning_options
@texture_options
@against_option
@click.option("--out", type=click.Path(file_okay=False), default=None,
              help="output folder (default: OUTPUT/reconstruction/<config hash>)")
def reconstruct(study, config, best_file, sets, dense, mesh, trim, blocks, mesh_depth, scale,
                markers, gcp, outliers, min_component, faces, reduce,
                texture, texture_from, against, out):
    """Pre-process the whole collection with one configuration, run SfM on it as one dataset,
    densify, and optionally mesh and scale it. Stages already done are skipped."""
    from reconstruct import Options
    from reconstruct import reconstruct as run_reconstruction
    from reconstruct.stereo_final import is_stereo_study, stereo_final

    from ..core.best import read_configuration
    from ..core.errors import DoeError
    from ..core.study import load_study

    if best_file and config:
        raise DoeError("give --config or --best, not both")
    trim = _trim(trim, DoeError)
    loaded = load_study(study)
    if is_stereo_study(loaded):
        _check_stereo_options(DoeError)
        click.echo(_stereo_text(stereo_final(loaded, config, sets)))
        return
    if best_file:
        config = read_configuration(Path(best_file), loaded.file)
    result = run_reconstruction(loaded, Options(
        config=config, sets=sets, dense=dense, mesh=mesh, trim=trim, blocks=blocks,
        mesh_depth=mesh_depth,
        scale=scale, markers=markers, gcp=gcp, outliers=outliers, min_component=min_component,
        faces=faces, reduce=reduce, texture=_given("texture", texture),
        texture_from=_given("texture_from", texture_from), out=out,
        progress=sys.stderr.isatty(), against=against))
    click.echo(_describe(result) + against_text(result))


def _given(name: str, value):
    """The option's value when the command line gave it, else None: the study's
    `reconstruction:` section (then the default) decides."""
    from click.core import ParameterSource

    source = click.get_current_context().get_parameter_source(name)
    return value if source == ParameterSource.COMMANDLINE else None


# what `doe reconstruct` takes for a study of stereo sets: the rest builds an SfM model
STEREO_OPTIONS = ("study", "config", "sets")


def _check_stereo_options(error) -> None:
    """One line naming the first option given that a stereo study's final model has no use
    for (its clouds are the runs' own, meshed as they are), instead of ignoring it."""
    from click.core import ParameterSource

    context = click.get_current_context()
    for param in context.command.params:
        if param.name not in STEREO_OPTIONS and \
                context.get_parameter_source(param.name) == ParameterSource.COMMANDLINE:
            flag = param.opts[0]
            raise error(f"{flag} builds an SfM model; a study of stereo sets takes --config "
                        f"and --sets only (its final models are the chosen runs' clouds)")


def _stereo_text(result: dict) -> str:
    """One line per object and water: the cloud and mesh written."""
    lines = []
    for model in result["models"]:
        water = "" if model["clay"] is None else (
            " in air" if model["clay"] == "air" else f" in water with {model['clay']} mg/l clay")
        levels = ",".join(f"{k}={v}" for k, v in model["levels"].items())
        mesh = f"{model['faces']} mesh faces" if model["faces"] else model.get("mesh_error", "")
        lines.append(f"{model['set']}{water} ({levels}): {model['points']} points, {mesh}")
    return "\n".join(lines) + f"\nOutput in {result['out_dir']}"


def _trim(text: str, error):
    """--trim: "auto", or a density trim >= 0."""
    if text == "auto":
        return text
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value >= 0:
        raise error(f"--trim: give auto or a number >= 0, not {text!r}")
    return value


def _describe(result: dict) -> str:
    stages = result["stages"]
    parts = [f"{stages['sparse']['registered']}/{stages['sparse']['images']} images, "
             f"{stages['sparse']['points']} sparse points"]
    if "dense" in stages:
        parts.append(f"{stages['dense']['points']} dense points ({stages['dense']['method']})")
    if "mesh" in stages:
        mesh = stages["mesh"]
        kept = f", {mesh['kept_pct']:.0f} % of the Poisson surface kept by --trim " \
            f"{mesh['trim']}" if "kept_pct" in mesh else ""
        parts.append(f"{mesh['faces']} mesh faces{kept}")
    if "scale" in stages:
        parts.append(f"scale ×{stages['scale']['factor']:.6g}")
    if "pictures" in stages:
        parts.append("pictures of the mesh in pictures/")
    return "; ".join(parts) + f". Output in {result['out_dir']}" + _blocks_text(stages) + \
        cleaning_text(stages) + markers_text(stages) + \
        texture_text(stages)


def _blocks_text(stages: dict) -> str:
    """'\n2 blocks: block_1 384 images, block_2 116 images (dense: 1.2e+05 points); 22 images
    in none' when SfM split the images; '' for one block."""
    from reconstruct.summary import block_rows

    rows = block_rows(stages["sparse"], stages.get("blocks", {}))
    if not rows:
        return ""
    parts = []
    for row in rows:
        made = f" (dense: {row['dense_points']} points)" if "dense_points" in row else \
            (f" (no dense model: {row['error']})" if "error" in row else "")
        parts.append(f"{row['block']} {row['images']} images{made}")
    none = len(stages["sparse"].get("unplaced_images", []))
    return f"\n{len(rows)} blocks: " + ", ".join(parts) + f"; {none} images in none"


COMMANDS = [reconstruct]
