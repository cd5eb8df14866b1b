"""Commands that read a study without running it: validate, grid, schema."""

from __future__ import annotations

import json

import click

from ..core.grid import expand
from ..core.sets import set_images
from ..core.stacks import describe_stacks
from ..core.study import load_study


def study_argument(func):
    return click.argument("study", type=click.Path(dir_okay=False))(func)


def describe(study, runs) -> list[str]:
    """The human summary `doe validate` prints."""
    cells = {tuple(run.levels.values()) for run in runs}
    lines = [f"Study {study.name}: {len(study.factors)} factors, {len(cells)} cells × "
             f"{study.spec.replicates} replicate(s) = {len(runs)} runs",
             f"Output: {study.output}", "Factors:"]
    for factor in study.factors.values():
        role = "" if factor.role in ("other", factor.name) else f" (role {factor.role})"
        lines.append(f"  {factor.name}{role}: {', '.join(factor.level_names)}")
    lines.append("Image sets:")
    for image_set in study.sets.values():
        lines.append(f"  {image_set.name}: {_set_summary(image_set, study)}")
    lines += [f"Warning: {warning}" for warning in _baseline_warnings(study)]
    for constraint in study.spec.constraints:
        text = (f"exclude {constraint.exclude}" if constraint.exclude
                else f"when {constraint.when} then {constraint.then}")
        lines.append(f"Constraint: {text}")
    for analysis in study.spec.analyses:
        lines.append(f"Analysis {analysis.name}: model={analysis.model}, SS type "
                     f"{analysis.sstype}, responses {', '.join(analysis.responses or ['default'])}"
                     f", family {analysis.family}"
                     + (f", random {', '.join(analysis.random)}" if analysis.random else ""))
    return lines


def _set_summary(image_set, study) -> str:
    if image_set.is_synthetic:
        params = image_set.synthetic
        kind = f"synthetic {params.get('preset') or params.get('layout')}"
        if image_set.is_stereo:
            kind += f" (stereo rig, {params['size']})"
        if image_set.is_stack:
            kind += f": {params['views']} views × {params['stack']} frames (focus stacks)"
        return kind
    if image_set.stacks:
        return f"{describe_stacks(list(image_set.stacks))} (focus stacks) in {image_set.folder}"
    if image_set.stereo is not None:
        return f"stereo rig: {image_set.stereo.describe()} in {image_set.folder}"
    frames = study.factor_for_role("FRAMES")
    if image_set.is_video and frames is not None:
        counts = ", ".join(
            f"{level.name} {len(set_images(study, image_set.name, frames=level.params))}"
            for level in frames.levels)
        return f"frames of {image_set.video.name} kept by each FRAMES level: {counts}"
    return f"{len(image_set.images)} images in {image_set.folder}"


def _baseline_warnings(study) -> list[str]:
    """Synthetic sets whose untreated images are unlikely to orient (scenes.baseline)."""
    from scenes.baseline import BASELINE_LIMITS, baseline_warning

    found = (baseline_warning(image_set.name, image_set.synthetic)
             for image_set in study.sets.values()
             if image_set.is_synthetic and not image_set.is_stack
             and image_set.synthetic.get("layout") in BASELINE_LIMITS)
    return [warning for warning in found if warning]


@click.command()
@study_argument
def validate(study):
    """Check a study file and print its factors, levels, cell and run counts and analyses."""
    loaded = load_study(study)
    click.echo("\n".join(describe(loaded, expand(loaded))))


def grid_rows(study, runs) -> list[dict]:
    return [{"run_id": run.run_id, **run.levels, "replicate": run.replicate, "seed": run.seed}
            for run in runs]


@click.command()
@study_argument
@click.option("--format", "fmt", type=click.Choice(["table", "csv", "json"]), default="table",
              show_default=True, help="output format")
def grid(study, fmt):
    """List every run of the study (one line per run, with its content-hash id)."""
    import pandas as pd

    loaded = load_study(study)
    table = pd.DataFrame(grid_rows(loaded, expand(loaded)))
    if fmt == "csv":
        click.echo(table.to_csv(index=False), nl=False)
    elif fmt == "json":
        click.echo(json.dumps(table.to_dict(orient="records"), indent=1))
    else:
        click.echo(table.to_string(index=False))


@click.command()
def schema():
    """Print the JSON Schema of study files (for editor completion)."""
    from ..core.schema import StudyFile

    click.echo(json.dumps(StudyFile.model_json_schema(), indent=2))


COMMANDS = [validate, grid, schema]
