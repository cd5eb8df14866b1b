"""The factor grid: cartesian product in declared order, minus constraints, times replicates.

Every run gets an id that is a hash of everything that determines its result — the resolved
method and its parameters and code version, channel, pyramid level, the image set's content
fingerprint, the camera prior, the SfM options, the seed and the runner's version — never of
names or YAML formatting. Same id → same result → never computed twice.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, replace
from typing import Any, Iterator

from . import registry
from .levels import Factor, Level, as_level_list
from .placed import cell_replicates
from .runspec import MethodSpec, RunSpec
from .sets import set_fingerprint, synthetic_params, with_set_defaults

# Bump when the runner changes what a run computes (metrics, SfM calls).
RUNNER_VERSION = "2"
# Bump when a stereo run computes otherwise (cleaning, responses; the techniques have their own
# versions): stereo run ids hash this instead of the SfM runner's and pycolmap's versions.
STEREO_RUNNER_VERSION = "1"


@dataclass(frozen=True)
class Run:
    run_id: str
    cell_id: str
    levels: dict[str, str]   # factor name → level name, in declared order
    replicate: int
    seed: int
    spec: RunSpec            # everything that determines the result (what run_id hashes)


def deep_merge(base: dict, extra: dict) -> dict:
    """Nested merge of option mappings; `extra` wins."""
    out = dict(base)
    for key, value in extra.items():
        out[key] = deep_merge(out[key], value) if isinstance(value, dict) and isinstance(
            out.get(key), dict) else value
    return out


def content_hash(obj: Any, length: int = 16) -> str:
    """A stable hash of JSON-able data: independent of key order and formatting."""
    blob = json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:length]


def matches(levels: dict[str, str], condition: dict[str, Any]) -> bool:
    """True when every factor named in `condition` has one of the listed levels."""
    return all(levels.get(name) in as_level_list(value) for name, value in condition.items())


def allowed(levels: dict[str, str], constraints) -> bool:
    for constraint in constraints:
        if constraint.exclude and matches(levels, constraint.exclude):
            return False
        if constraint.when and constraint.then and matches(levels, constraint.when) \
                and not matches(levels, constraint.then):
            return False
    return True


def iter_cells(study) -> Iterator[dict[str, str]]:
    """Cells (one level per factor) in declared order, constraints applied."""
    factors = list(study.factors.values())
    for combination in itertools.product(*(f.levels for f in factors)):
        levels = {f.name: level.name for f, level in zip(factors, combination)}
        if allowed(levels, study.spec.constraints):
            yield levels


def design_cells(study) -> list[dict[str, str]]:
    """The cells the study runs: the grid after constraints (`design: {type: full}`), or the
    fraction / optimal subset the design chooses from it, then the `augment:` cells not yet in.
    """
    cells = list(iter_cells(study))
    if study.spec.design.type != "full":
        cells = registry.cell_chooser()(study, cells)
    seen = {tuple(cell.items()) for cell in cells}
    for extra in study.spec.augment:
        cell = {name: str(extra[name]) for name in study.factors}
        if tuple(cell.items()) not in seen:
            seen.add(tuple(cell.items()))
            cells.append(cell)
    return cells


def chosen(study, levels: dict[str, str]) -> dict[str, tuple[Factor, Level]]:
    return {name: (study.factors[name], study.factors[name].level(level))
            for name, level in levels.items()}


def role_level(study, levels: dict[str, str], role: str) -> Level | None:
    for factor, level in chosen(study, levels).values():
        if factor.role == role:
            return level
    return None


def resolve_cell(study, levels: dict[str, str], set_name: str | None = None) -> RunSpec:
    """What a cell means: method + parameters, channel, pyramid, set, SfM options.

    The set comes from the SET level, else `set_name`, else the study's only set.
    """
    picked = [level for _, level in chosen(study, levels).values()]
    en, ch = role_level(study, levels, "EN"), role_level(study, levels, "CH")
    pyr, set_level = role_level(study, levels, "PYR"), role_level(study, levels, "SET")
    method = registry.methods()[en.value if en else "OR"]
    params = dict(en.params) if en else {}
    sfm, synthetic = dict(study.spec.sfm), {}
    for level in picked:
        if level.method_only in (None, en.name if en else None):
            params.update(level.enhance)
        sfm = deep_merge(sfm, level.sfm)
        synthetic.update(level.synthetic)
    set_name = set_level.value if set_level else (set_name or next(iter(study.sets)))
    image_set, frames = framed_set(study.sets[set_name], role_level(study, levels, "FRAMES"))
    sfm = with_set_defaults(sfm, image_set)   # e.g. sequential matching for a video's frames
    if image_set.reference_image and method.uses_set_reference:
        params.setdefault("reference_image", image_set.reference_image)
    return RunSpec(
        method=MethodSpec(name=method.name, version=method.version,
                          params=method.resolve({k: v for k, v in params.items()
                                                 if k != "reference_image"}),
                          reference_image=params.get("reference_image")),
        channel=ch.value if ch else "RGB",
        pyramid=pyr.value if pyr else 0,
        set=set_name,
        synthetic=synthetic_params(image_set, synthetic) if image_set.is_synthetic else None,
        images=set_fingerprint(image_set, synthetic),
        camera=image_set.camera,
        sfm=sfm,
        fusion=fusion_spec(role_level(study, levels, "FUSION")) if image_set.is_stack else None,
        raw=raw_spec(role_level(study, levels, "RAW"), image_set.reference_image)
        if image_set.is_raw else None,
        frames=frames,
        stereo=technique_spec(role_level(study, levels, "TECH")) if image_set.is_stereo
        else None,
    )


def technique_spec(level: Level | None) -> MethodSpec:
    """The stereo technique of a TECH level, its defaults filled in (the study checks declare
    a TECH factor whenever the sets are stereo sets)."""
    technique = registry.techniques()[level.value]
    return MethodSpec(name=technique.name, version=technique.version,
                      params=technique.resolve(dict(level.params)))


def framed_set(image_set, level: Level | None):
    """(the set as a run of the FRAMES `level` sees it, the level's selection or None): a
    video set's frames chosen by the level instead of the set's own selection, so its
    fingerprint (the run id) follows the level's parameters. The study checks admit a FRAMES
    factor only when every set is a video."""
    if level is None or not image_set.is_video:
        return image_set, None
    return replace(image_set, frames=level.params), dict(level.params)


def fusion_spec(level: Level | None) -> MethodSpec:
    """The fusion of a stack set's views: the FUSION level's method with its defaults filled in
    (the study checks declare a FUSION factor whenever a set holds stacks)."""
    method = registry.fusions()[level.value]
    return MethodSpec(name=method.name, version=method.version,
                      params=method.resolve(dict(level.params)))


def raw_spec(level: Level | None, set_reference: str | None = None) -> MethodSpec:
    """The development of a RAW set's files: the RAW level's parameters with the developer's
    defaults filled in (no RAW factor: the defaults, camera white balance). Only a grey-card
    white balance reads a reference image (the level's, else the set's `set_reference`; None:
    the first file)."""
    developer = registry.raw_developer()
    params = dict(level.params) if level else {}
    reference = params.pop("reference_image", None) or set_reference
    params = developer.resolve(params)
    return MethodSpec(name=developer.name, version=developer.version, params=params,
                      reference_image=reference if params["wb"] == "greycard" else None)


def expand(study) -> list[Run]:
    """All runs of the study: cells × replicates (a response surface's centre point × its
    `center` count too), each with its content-hash id."""
    import pycolmap

    runs = []
    for levels in design_cells(study):
        cell = resolve_cell(study, levels)
        # the set's name labels the cell, but only its content fingerprint decides the result
        identity = cell.identity()
        cell_id = content_hash(identity)
        versions = {"runner": RUNNER_VERSION, "pycolmap": pycolmap.__version__} \
            if cell.stereo is None else {"stereo_runner": STEREO_RUNNER_VERSION}
        for replicate in range(cell_replicates(study, levels)):
            seed = study.spec.seed + replicate
            spec = cell.with_seed(seed)
            run_id = content_hash({**identity, "seed": seed, **versions})
            runs.append(Run(run_id=run_id, cell_id=cell_id, levels=levels,
                            replicate=replicate, seed=seed, spec=spec))
    return runs
