"""Checks that look at several parts of a study at once (run after the schema and the levels)."""

from __future__ import annotations

from pathlib import Path

from . import registry
from .errors import DoeError, did_you_mean
from .grid import allowed, deep_merge, iter_cells, role_level
from .images import image_size
from .levels import BLOCK_ROLES, LevelError, as_level_list, check_method_params
from .markers import parse_markers
from .raw_files import SENSOR_GREEN, raw_size
from .responses import ACCURACY_RESPONSES, RESPONSES
from .responses import response as response_entry


def check_study(study) -> None:
    _check_set_factor(study)
    _check_stacks(study)
    _check_raw(study)
    _check_sfm(study)
    _check_level_overrides(study)
    _check_reference_boxes(study)
    for index, constraint in enumerate(study.spec.constraints):
        where = ("constraints", index)
        if not (constraint.exclude or (constraint.when and constraint.then)):
            raise study.error(where, "a constraint has `exclude`, or `when` with `then`")
        for key in ("when", "then", "exclude"):
            _check_condition(study, where + (key,), getattr(constraint, key))
    _check_analyses(study)
    _check_selection(study)
    _check_reconstruction(study)
    _check_grid(study)
    _check_design(study)
    _check_augment(study)


def _check_set_factor(study) -> None:
    if study.factor_for_role("SET") is None and len(study.sets) > 1:
        raise study.error(("factors",), f"{len(study.sets)} image sets but no SET factor; "
                          f"add `SET: [{', '.join(study.sets)}]`")


def _check_stacks(study) -> None:
    """A FUSION factor fuses focus stacks, so it comes with stack sets and only with them."""
    fusion = study.factor_for_role("FUSION")
    for image_set in study.sets.values():
        if image_set.is_stack and fusion is None:
            raise study.error(("sets", image_set.name),
                              f"set {image_set.name!r} holds focus stacks: add a FUSION factor "
                              f"(e.g. `FUSION: [SHARPEST, PYRAMID]`) to fuse each view")
        if fusion is not None and not image_set.is_stack:
            raise study.error(("factors", fusion.name),
                              f"FUSION levels fuse focus stacks, but set {image_set.name!r} holds "
                              f"single images (declare `stack: true` for a folder of stacks)")


def _check_raw(study) -> None:
    """RAW levels develop RAW files, and G_raw is a RAW file's green photosites: a RAW factor
    comes with RAW sets only (as FUSION with stack sets), and no cell pairs G_raw with a set of
    ordinary images. A RAW set without a RAW factor is developed with the defaults."""
    raw = study.factor_for_role("RAW")
    ordinary = [s.name for s in study.sets.values() if not s.is_raw]
    if raw is not None and ordinary:
        raise study.error(("factors", raw.name),
                          f"RAW levels develop camera RAW files, but set {ordinary[0]!r} holds "
                          f"ordinary images (a RAW set is a folder of RAW files only)")
    ch = study.factor_for_role("CH")
    if ch is None or SENSOR_GREEN not in ch.level_names or not ordinary:
        return
    for cell in iter_cells(study):
        set_level = role_level(study, cell, "SET")
        name = set_level.value if set_level else next(iter(study.sets))
        if cell[ch.name] == SENSOR_GREEN and not study.sets[name].is_raw:
            raise study.error(("factors", ch.name),
                              f"{SENSOR_GREEN} is the green photosites of a RAW set, and set "
                              f"{name!r} holds ordinary images: exclude the pair with a "
                              f"constraint, e.g. {{exclude: {{CH: {SENSOR_GREEN}, SET: {name}}}}}")


def _check_sfm(study) -> None:
    # imported here, not at the top: pycolmap takes ~0.3 s to load, and `doe --help` should not
    from .sfm_options import OptionError, validate_sfm

    try:
        validate_sfm(study.spec.sfm)
    except OptionError as error:
        raise study.error(("sfm",) + error.path, str(error)) from None
    for factor in study.factors.values():
        for index, level in enumerate(factor.levels):
            if level.sfm:
                try:
                    validate_sfm(deep_merge(study.spec.sfm, level.sfm))
                except OptionError as error:
                    path = ("factors", factor.name, "levels", level.name, "sfm") + error.path
                    raise study.error(path, str(error)) from None


def _check_level_overrides(study) -> None:
    """`enhance:` overrides must be parameters of every method they can meet."""
    known = registry.methods()
    en = study.factor_for_role("EN")
    methods = {level.name: known[level.value] for level in en.levels} if en else \
        {"OR": known["OR"]}
    for factor in study.factors.values():
        for level in factor.levels:
            where = ("factors", factor.name, "levels", level.name)
            for en_level, method in methods.items():
                if level.method_only not in (None, en_level):
                    continue
                try:
                    check_method_params(method, level.enhance, ())
                except LevelError as error:
                    raise study.error(where + ("enhance",) + error.path, str(error)) from None
            if level.synthetic:
                _check_synthetic_override(study, where, level.synthetic)


def _check_reference_boxes(study) -> None:
    """A method's `box` (WB's grey card, or a RAW level's) must lie inside its reference image,
    in every folder set: checked here, before any run, rather than by each run failing on it.
    A RAW file's box is in its developed pixels."""
    levels = [(factor, level) for factor in (study.factor_for_role("EN"),
                                             study.factor_for_role("RAW")) if factor
              for level in factor.levels]
    for en, level in levels:
        box = level.params.get("box")
        if box is None:
            continue
        for image_set in study.sets.values():
            if image_set.folder is None or not image_set.images:
                continue
            name = level.params.get("reference_image") or image_set.reference_image \
                or image_set.images[0]
            path = image_set.folder / name
            if not path.is_file():
                continue
            width, height = raw_size(path) if image_set.is_raw else image_size(path)
            try:
                x, y, w, h = (int(v) for v in box)
                inside = w >= 1 and h >= 1 and x >= 0 and y >= 0 and x + w <= width \
                    and y + h <= height
            except (TypeError, ValueError):
                inside = False
            if not inside:
                raise study.error(("factors", en.name, "levels", level.name, "box"),
                                  f"{box} is not a box [x, y, width, height] inside {name} of "
                                  f"set {image_set.name!r} ({width}×{height} px)")


def _check_synthetic_override(study, where, overrides) -> None:
    validate_spec = registry.set_source("synthetic").validate
    for image_set in study.sets.values():
        if not image_set.is_synthetic:
            raise study.error(where + ("synthetic",),
                              f"set {image_set.name!r} is a folder; `synthetic` overrides need "
                              f"synthetic sets")
        try:
            validate_spec({**image_set.synthetic, **overrides})
        except ValueError as error:
            raise study.error(where + ("synthetic",), str(error)) from None


def _check_condition(study, where, condition) -> None:
    for name, value in (condition or {}).items():
        if name not in study.factors:
            raise study.error(where + (name,), f"unknown factor {name!r}"
                              f"{did_you_mean(name, study.factors)} (factors: "
                              f"{', '.join(study.factors)})")
        names = study.factors[name].level_names
        for level in as_level_list(value):
            if level not in names:
                raise study.error(where + (name,), f"{name} has no level {level!r}"
                                  f"{did_you_mean(level, names)} (levels: {', '.join(names)})")


def _check_responses(study, where, responses) -> None:
    for index, response in enumerate(responses):
        if response not in RESPONSES:
            raise study.error(where + (index,), f"unknown response {response!r}"
                              f"{did_you_mean(response, RESPONSES)} (responses: "
                              f"{', '.join(RESPONSES)})")


def _check_analyses(study) -> None:
    seen = set()
    for index, analysis in enumerate(study.spec.analyses):
        where = ("analyses", index)
        if analysis.name in seen:
            raise study.error(where + ("name",), f"duplicate analysis name {analysis.name!r}")
        seen.add(analysis.name)
        _check_responses(study, where + ("responses",), analysis.responses or [])
        for i, name in enumerate(analysis.factors or []):
            if name not in study.factors:
                raise study.error(where + ("factors", i), f"unknown factor {name!r}"
                                  f"{did_you_mean(name, study.factors)}")
        _check_condition(study, where + ("where",), analysis.where)
        _check_condition(study, where + ("exclude",), analysis.exclude)
        _check_condition(study, where + ("control",), analysis.control)
        for name, value in (analysis.control or {}).items():
            if isinstance(value, list):
                raise study.error(where + ("control", name), "a control is one level")
        _check_family(study, where, analysis)
        _check_random(study, where, analysis)
        _check_model(study, where + ("model",), analysis)


def _check_family(study, where, analysis) -> None:
    """A binomial model needs counts: every response it names must declare its trials."""
    if analysis.family not in ("binomial", "quasibinomial"):
        return
    for index, name in enumerate(analysis.responses or []):
        entry = response_entry(name)
        if entry is not None and not entry.is_count:
            counts = [r for r in RESPONSES if response_entry(r).is_count]
            raise study.error(where + ("responses", index),
                              f"family {analysis.family} needs a count response (successes of "
                              f"trials); {name!r} declares no trials (count responses: "
                              f"{', '.join(counts)})")


def _check_random(study, where, analysis) -> None:
    random = analysis.random or []
    if analysis.random_interactions and not random:
        raise study.error(where + ("random_interactions",),
                          "random_interactions needs `random:` (e.g. random: [SET])")
    if analysis.ddf != "satterthwaite" and not random:
        raise study.error(where + ("ddf",), "ddf is the mixed model's: it needs `random:` "
                          "(e.g. random: [SET])")
    if random and analysis.family in ("binomial", "quasibinomial"):
        raise study.error(where + ("random",), f"random blocks with family {analysis.family} "
                          f"would need a generalised linear mixed model, which sfm-doe does not "
                          f"fit; use family gaussian, auto or art with random")
    for index, name in enumerate(random):
        if name not in study.factors:
            raise study.error(where + ("random", index), f"unknown factor {name!r}"
                              f"{did_you_mean(name, study.factors)}")
        if name in (analysis.factors or []):
            raise study.error(where + ("random", index), f"random factor {name!r} is also a "
                              f"fixed factor of this analysis; list it in `random` or in "
                              f"`factors`, not both")
    fixed = [f for f in (analysis.factors or study.factors) if f not in random]
    chosen = analysis.random_interactions
    for index, name in enumerate(chosen if isinstance(chosen, list) else []):
        if name not in fixed:
            raise study.error(where + ("random_interactions", index),
                              f"random_interactions names {name!r}, which is not a fixed factor "
                              f"of this analysis (fixed: {', '.join(fixed)})")

def _check_model(study, where, analysis) -> None:
    """Parse the model with the analysis layer's own parser, over the factors it will use."""
    parse = registry.model_parser()
    if parse is None:
        return
    try:
        parse(analysis.model, list(analysis.factors or study.factors))
    except ValueError as error:
        raise study.error(where, str(error)) from None


def _check_selection(study) -> None:
    selection = study.spec.selection
    for response, goal in selection.goals.items():
        if response not in RESPONSES:
            raise study.error(("selection", "goals", response), f"unknown response "
                              f"{response!r}{did_you_mean(response, RESPONSES)}")
        if goal.goal == "target" and goal.target is None:
            raise study.error(("selection", "goals", response),
                              "goal 'target' needs a 'target' value")
    if selection.cost and selection.cost not in RESPONSES:
        raise study.error(("selection", "cost"), f"unknown response {selection.cost!r}"
                          f"{did_you_mean(selection.cost, RESPONSES)}")
    if selection.per is not None and selection.per not in study.factors:
        raise study.error(("selection", "per"), f"unknown factor {selection.per!r}"
                          f"{did_you_mean(selection.per, study.factors)}")
    if selection.per is not None and study.factors[selection.per].role not in BLOCK_ROLES:
        raise study.error(("selection", "per"), f"per: a block the selection does not choose "
                          f"({' or '.join(BLOCK_ROLES)}), not {selection.per}, which it chooses")
    names = [a.name for a in study.spec.analyses]
    if selection.analysis and selection.analysis not in names:
        raise study.error(("selection", "analysis"), f"unknown analysis {selection.analysis!r}"
                          f"{did_you_mean(selection.analysis, names)}")


def _check_reconstruction(study) -> None:
    spec = study.spec.reconstruction
    if isinstance(spec.config, dict):
        _check_condition(study, ("reconstruction", "config"), spec.config)
    if isinstance(spec.sets, list):
        for index, name in enumerate(spec.sets):
            if name not in study.sets:
                raise study.error(("reconstruction", "sets", index), f"unknown image set "
                                  f"{name!r}{did_you_mean(name, study.sets)}")
    where = ("reconstruction",)
    if spec.markers is not None:
        try:
            parse_markers(spec.markers, "markers")
        except DoeError as error:
            raise study.error(where + ("markers",), str(error)) from None
    if spec.gcp is not None and not (Path(study.file).resolve().parent / spec.gcp).is_file():
        raise study.error(where + ("gcp",), f"no such file: {spec.gcp}")
    if spec.gcp is not None and spec.markers is None:
        raise study.error(where + ("gcp",), "gcp needs markers: the dictionary of the markers "
                          "it names")
    if spec.faces is not None and spec.reduce is not None:
        raise study.error(where + ("reduce",), "give faces or reduce, not both")
    if spec.texture and not spec.mesh:
        raise study.error(where + ("texture",), "texture needs the mesh: add mesh: true")


def _check_grid(study) -> None:
    """The grid must hold runs, and none that cannot exist (a single band split into R/G/B)."""
    methods = registry.methods()
    count = 0
    for levels in iter_cells(study):
        count += 1
        en, ch = role_level(study, levels, "EN"), role_level(study, levels, "CH")
        if en and ch and methods[en.value].single_band and ch.value != "RGB":
            en_name = study.factor_for_role("EN").name
            ch_name = study.factor_for_role("CH").name
            raise study.error(("constraints",), f"{en_name}={en.name} gives a single band, so "
                              f"{ch_name}={ch.name} cannot exist; add the constraint "
                              f"{{when: {{{en_name}: {en.name}}}, then: {{{ch_name}: [RGB]}}}}")
    if count == 0:
        raise study.error(("constraints",), "the constraints remove every run: the grid is empty")


def _check_design(study) -> None:
    """What the design needs of the factors; the mathematics (budget against the model's
    parameter count, estimability) is checked when the design is built."""
    design = study.spec.design
    if design.type == "sequential":
        _check_sequential(study, design)
        _check_fixed_design(study, design.start, ("design", "start"))
    else:
        _check_fixed_design(study, design, ("design",))


def _check_sequential(study, design) -> None:
    if design.start is None:
        raise study.error(("design",), "a sequential design needs `start`, its first round's "
                          "design, e.g. {type: optimal, runs: 60}")
    if design.start.type not in ("full", "fractional", "optimal"):
        raise study.error(("design", "start", "type"), f"a sequential design starts from a "
                          f"full, fractional or optimal design, not {design.start.type}")
    if design.step is None:
        raise study.error(("design",), "a sequential design needs `step`, the runs each "
                          "round adds")
    goals = set(study.spec.selection.goals)
    if "goals" not in study.spec.selection.model_fields_set:
        goals |= set(ACCURACY_RESPONSES)
    for index, response in enumerate(design.stop.responses or []):
        if response not in goals:
            raise study.error(("design", "stop", "responses", index), f"the stop rule decides "
                              f"on the selection's goals; {response!r} is not one of them "
                              f"({', '.join(sorted(goals))})")


def _check_fixed_design(study, design, where: tuple) -> None:
    if design.type == "fractional":
        if (design.generators is None) == (design.resolution is None):
            raise study.error(where, "a fractional design has `generators` or "
                              "`resolution` (one of them)")
        for name, factor in study.factors.items():
            if len(factor.levels) != 2:
                raise study.error(("factors", name), f"a fractional design needs two-level "
                                  f"factors; {name} has {len(factor.levels)} levels")
        for name, product in (design.generators or {}).items():
            for factor in [name] + [f.strip() for f in str(product).lstrip("+-").split("*")]:
                if factor not in study.factors:
                    raise study.error(where + ("generators", name), f"unknown factor "
                                      f"{factor!r}{did_you_mean(factor, study.factors)} "
                                      f"(factors: {', '.join(study.factors)})")
    if design.type == "optimal":
        if design.runs is None:
            raise study.error(where, "an optimal design needs `runs`, its run budget")
        for index, condition in enumerate(design.keep):
            _check_condition(study, where + ("keep", index), condition)


def _check_augment(study) -> None:
    """Every augmented cell names one level of every factor and is allowed by the constraints."""
    for index, cell in enumerate(study.spec.augment):
        where = ("augment", index)
        missing = [name for name in study.factors if name not in cell]
        if missing:
            raise study.error(where, f"an augmented cell names every factor; {missing[0]} "
                              f"is missing")
        _check_condition(study, where, cell)
        if not allowed({k: str(v) for k, v in cell.items()}, study.spec.constraints):
            raise study.error(where, "this cell is removed by the constraints")
