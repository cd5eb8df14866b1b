"""The typed schema of a study file (pydantic): structure, types and key names.

Meaning that needs more than one key at a time — do the levels exist, do constraints name real
levels, do image folders hold images — is checked afterwards in `doe.core.study`.
`doe schema` prints `StudyFile.model_json_schema()` so editors can complete study files.
"""

from __future__ import annotations

from typing import Any, Literal, Union

from pydantic import BaseModel, ConfigDict, Field

Scalar = Union[str, int, float, bool]
LevelSpec = Union[Scalar, dict[str, Any]]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class SyntheticSpec(Strict):
    """A generated underwater image set (see `doe synth --help` for the presets)."""

    model_config = ConfigDict(extra="allow")
    preset: str | None = Field(None, description="one of the seven set presets")
    layout: str | None = None
    images: int | None = Field(None, ge=2, description="number of images")
    size: str | None = Field(None, description="WIDTHxHEIGHT, e.g. 640x480")
    turbidity: str | None = Field(None, description="clear, T1, T2, T2.5, T3, T3.5 or T4")
    seed: int | None = None


class CameraSpec(Strict):
    """A camera prior for a folder of images (otherwise EXIF or pycolmap's default guess)."""

    model: str = "SIMPLE_RADIAL"
    focal_length_px: float | None = Field(None, gt=0, description="at full resolution")
    principal_point: tuple[float, float] | None = None
    per_size: bool = Field(False, description="allow images of several sizes in the set: one "
                                               "camera per size instead of one for the set")
    calibration: str | None = Field(None, description="a file `doe calibrate` wrote, relative "
                                     "to the study file: it gives the focal length, principal "
                                     "point and (as the model holds) distortion; model "
                                     "defaults to OPENCV")


class FramesSpec(Strict):
    """Which frames of a video set's clip become its images: a sampling (`every` or `count`),
    then optionally blur rejection (`select: sharp`) and keyframes by overlap."""

    every: Union[int, float, str] | None = Field(None, description="'0.5s': one frame per interval of "
                                          "seconds; 3: every third frame")
    count: int | None = Field(None, ge=2, description="this many frames spread evenly over "
                              "the clip")
    select: Literal["sharp"] | None = Field(None, description="sharp: drop blurred frames "
                                            "(variance of the Laplacian)")
    sharpness: float | None = Field(None, gt=0, lt=1, description="select: sharp: drop a frame "
                                    "under this share of its neighbours' median (default 0.5)")
    overlap: float | None = Field(None, gt=0, lt=1, description="keep a frame when the share of "
                                  "the last kept frame's tracked features would fall under this")


class StereoSpec(Strict):
    """A fixed two-camera rig's capture of one object (passive pair and/or active sequences)."""

    calibration: str | None = Field(None, description="the rig's calibration file (doe "
                                    "calibrate --stereo LEFT RIGHT writes one), relative to "
                                    "the study file")
    cameras: tuple[str, str] = Field(("left", "right"), description="the cameras' names in "
                                     "the file patterns, left first")
    passive: str | None = Field(None, description="the passive pair, e.g. 'passive/{cam}.png' "
                                "(the default)")
    active: str | None = Field(None, description="the structured-light sequences in projection "
                               "order, e.g. 'active/{cam}_{index}.png' (the default)")
    mask: str | None = Field(None, description="the object's pixels in the left image, white = "
                             "object")
    sample: Literal["plane", "cylinder"] | None = Field(
        None, description="an accuracy sample: its best-fit residual is a response")


class ImageSetSpec(Strict):
    """An image set: a folder of images, a synthetic scene, or frames of a video clip."""

    path: str | None = Field(None, description="folder of images, relative to the study file")
    synthetic: SyntheticSpec | None = None
    video: str | None = Field(None, description="a video clip, relative to the study file: its "
                              "frames (see `frames`) are the set's images")
    frames: FramesSpec | None = Field(None, description="video: which frames to keep")
    camera: CameraSpec | None = None
    ground_truth: str | None = Field(None, description="COLMAP model folder with known poses")
    reference_image: str | None = Field(None, description="reference image for HIST")
    masks: str | None = Field(None, description="folder of masks of a folder set, one per image "
                              "with the same name (any image suffix), white = keep: a masked "
                              "background gives no features")
    description: str | None = None
    stack: bool = Field(False, description="views are focus stacks: one sub-folder per view "
                        "(frames in file-name order), or frames named by `pattern`")
    pattern: str | None = Field(None, description="frame names of a stack set, e.g. "
                                "'{view}_{slice}.jpg' (slice: the focus index)")
    stereo: StereoSpec | None = Field(None, description="the folder is a stereo rig's capture "
                                      "(TECH runs instead of SfM)")


class FactorSpec(Strict):
    """A factor: its levels, and the role it plays when its name is not EN/PYR/CH/SET."""

    role: Literal["EN", "PYR", "CH", "SET", "FUSION", "RAW", "FRAMES", "TECH", "CLAY",
                  "other"] | None = None
    levels: Union[list[LevelSpec], dict[str, Any]] | None = None
    description: str | None = None
    range: tuple[float, float] | None = Field(
        None, description="continuous factor: [low, high], in `steps` equally spaced levels")
    steps: int = Field(3, ge=2, description="continuous factor: number of levels (odd: a centre)")
    applies_to: dict[str, str] | None = Field(
        None, description="continuous method parameter, e.g. {EN: ACE, param: alpha}")
    sfm: str | None = Field(None, description="continuous SfM option, e.g. "
                                              "extraction.sift.peak_threshold")


class ConstraintSpec(Strict):
    """`when` + `then`: when a run matches `when`, only the `then` levels are allowed.
    `exclude`: runs matching all of these factor levels are removed."""

    when: dict[str, Union[Scalar, list[Scalar]]] | None = None
    then: dict[str, Union[Scalar, list[Scalar]]] | None = None
    exclude: dict[str, Union[Scalar, list[Scalar]]] | None = None
    reason: str | None = None


class AnalysisSpec(Strict):
    name: str
    responses: list[str] | None = None
    factors: list[str] | None = None
    where: dict[str, Union[Scalar, list[Scalar]]] | None = Field(
        None, description="keep only runs with these levels")
    exclude: dict[str, Union[Scalar, list[Scalar]]] | None = Field(
        None, description="drop runs with these levels")
    model: Union[int, str, list[str]] = Field(
        "interaction", description="linear | interaction | full | k | list of terms like 'A*B'")
    sstype: Literal[1, 2, 3] = 3
    ctype: Literal["tukey-kramer", "dunnett", "bonferroni", "holm", "dunn-sidak", "lsd",
                   "scheffe"] = Field("tukey-kramer", description="multiple comparisons; dunnett "
                                      "compares every level with its control")
    control: dict[str, Scalar] | None = Field(
        None, description="control level per factor, e.g. {EN: OR, PYR: 1, CH: RGB}: gains "
        "are against it and dunnett compares with it (default: each factor's first level)")
    alpha: float = Field(0.05, gt=0, lt=1)
    failed: Literal["drop", "zero"] = Field(
        "drop", description="failed/timed-out runs: drop them, or count them as zero")
    family: Literal["auto", "gaussian", "binomial", "quasibinomial", "art"] = Field(
        "gaussian", description="gaussian: n-way ANOVA exactly as MATLAB anovan (the default, so "
        "a study file keeps its meaning); binomial / quasibinomial: logistic model of a count "
        "response's successes of trials; art: aligned rank transform ANOVA; auto: binomial for "
        "count responses, gaussian otherwise, with a recommendation from the diagnostics")
    random: list[str] | None = Field(
        None, description="random blocking factors, e.g. [SET]: a linear mixed model (REML, "
        "Satterthwaite df) whose conclusions generalise to new levels of them")
    ddf: Literal["satterthwaite", "kenward-roger"] = Field(
        "satterthwaite", description="with random: the mixed model's denominator df "
        "(Kenward-Roger also adjusts the covariance of the fixed effects, as pbkrtest)")
    random_interactions: Union[bool, list[str]] = Field(
        False, description="with random: also random interactions of the set with every fixed "
        "factor (true) or with these factors")
    description: str | None = None


class GoalSpec(Strict):
    goal: Literal["max", "min", "target"] = "max"
    weight: float = Field(1.0, gt=0)
    target: float | None = None
    low: float | None = None
    high: float | None = None


class SelectionSpec(Strict):
    goals: dict[str, GoalSpec] = Field(default_factory=lambda: {
        "pct_oriented": GoalSpec(goal="max", weight=2.0),
        "pct_matched": GoalSpec(goal="max"),
        "mean_features": GoalSpec(goal="max"),
        "reproj_error_fullres_px": GoalSpec(goal="min"),
    })
    cost: str | None = Field("cpu_time_s", description="column to minimise among tied levels "
                             "(CPU seconds: stable under load, unlike wall time)")
    alpha: float = Field(0.05, gt=0, lt=1)
    analysis: str | None = Field(None, description="analysis whose subset the selection uses")
    per: str | None = Field(None, description="also choose a configuration for each level of "
                            "this block factor (e.g. SET: the best configuration per object)")


# The Poisson octree depth of the final mesh (`doe reconstruct --mesh-depth`): detail vs time.
POISSON_DEPTH = 10


class ReconstructionSpec(Strict):
    """The final model `doe reconstruct` builds; its options, given on the command line, win."""

    config: Union[Literal["best"], dict[str, Scalar]] = "best"
    sets: Union[Literal["all"], list[str]] = "all"
    dense: Literal["auto", "patchmatch", "cpu", "none"] = "auto"
    mesh: bool = False
    scale: str | None = Field(None, description="'IMG1:x,y IMG2:x,y=DIST' scale bar")
    markers: str | None = Field(None, description="markers in the images for scale, as "
                                "--markers: 'DICT:SIZE' or 'charuco:COLSxROWS:SQUARE'")
    gcp: str | None = Field(None, description="CSV of marker id,x,y,z, relative to the study "
                            "file (--gcp)")
    faces: Union[int, str] | None = Field(None, description="decimate the mesh to this many "
                                          "faces, e.g. 2M (--faces)")
    reduce: float | None = Field(None, gt=0, lt=1, description="or to this share of its faces "
                                 "(--reduce)")
    texture: bool = Field(False, description="a UV atlas and texture from the photographs, and "
                          "the exports (--texture; needs mesh)")
    texture_from: Literal["OR", "chosen"] | None = Field(
        None, description="texture from the originals (OR, the default) or the chosen "
        "configuration's images (--texture-from)")


class StopSpec(Strict):
    """When a sequential design stops adding rounds (besides its budget)."""

    stable_rounds: int = Field(2, ge=1, description="stop when the choice and every tie set "
                               "have not changed for this many rounds")
    alpha: float | None = Field(None, gt=0, lt=1, description="the tie rule's level while "
                                "the sequence runs (default: the selection's alpha)")
    responses: list[str] | None = Field(None, description="decide on these of the selection's "
                                        "goals only (default: all of them)")


class DesignSpec(Strict):
    """Which cells of the grid (after constraints) are run: all of them (`full`), a regular
    two-level fraction, a D-/I-optimal subset for a stated model, a space-filling design or a
    response-surface design over the continuous factors (those two choose the continuous
    factors' values themselves), or a sequence of rounds that adds cells where the choice is
    still open (`sequential`)."""

    type: Literal["full", "fractional", "optimal", "space_filling", "response_surface",
                  "sequential"] = "full"
    generators: dict[str, str] | None = Field(
        None, description="fractional: generated factor -> product of base factors, e.g. "
                          "{SET: EN*PYR}")
    resolution: Union[Literal["III", "IV", "V", "VI", "VII", "VIII"], int] | None = Field(
        None, description="fractional: minimum-aberration fraction of this resolution")
    runs: int | None = Field(None, ge=1, description="optimal: run budget (cells); "
                             "space_filling: number of points over the continuous factors")
    model: Union[int, str, list[str]] = Field(
        "linear", description="the model the design must estimate (same syntax as analyses; "
                              "response_surface: quadratic)")
    criterion: Literal["D", "I"] = "D"
    keep: list[dict[str, Union[Scalar, list[Scalar]]]] = Field(
        default_factory=list, description="optimal: every cell matching one of these is in")
    seed: int = Field(0, description="seed of the exchange algorithm's random starts (of the "
                                     "Latin hypercube for space_filling)")
    method: Literal["lhs", "maximin"] = Field(
        "maximin", description="space_filling: a Latin hypercube, or the maximin one of many")
    discrete: Literal["crossed", "balanced"] = Field(
        "crossed", description="space_filling: every point with every combination of the "
        "categorical factors, or the points dealt out evenly over those combinations (the "
        "SET factor is always crossed)")
    kind: Literal["ccd", "bbd"] = Field(
        "ccd", description="response_surface: central composite or Box-Behnken")
    alpha: Union[Literal["rotatable", "face"], float] = Field(
        "rotatable", description="ccd: axial distance in coded units (range = -1..+1)")
    center: int | None = Field(None, ge=0, description="response_surface: runs at the centre "
                               "(default 4 for ccd, 3 for bbd), each with its own seed")
    start: DesignSpec | None = Field(None, description="sequential: the first round's design "
                                     "(full, fractional or optimal)")
    step: int | None = Field(None, ge=1, description="sequential: runs added per round")
    budget: int | None = Field(None, ge=1, description="sequential: most runs in all (default: "
                               "every cell the selection's analysis reads)")
    stop: StopSpec = Field(default_factory=StopSpec, description="sequential: the stop rule")
    focus: Literal["tied", "all"] = Field(
        "tied", description="sequential: rounds draw from the cells whose levels are all still "
                            "tied with the best, or from every cell")


class ClusterSpec(Strict):
    """Worker jobs on a batch scheduler (`doe run --backend slurm|pbs|sge|lsf`): each job is
    one Dask worker that makes `cores` runs at once; between `minimum_jobs` and `jobs` of
    them are queued as the study needs them."""

    backend: Literal["slurm", "pbs", "sge", "lsf"] | None = Field(
        None, description="the scheduler (`doe run --backend` names it too)")
    queue: str | None = Field(None, description="partition (Slurm) or queue")
    account: str | None = Field(None, description="account (project) charged for the jobs")
    cores: int = Field(1, ge=1, description="cores per worker job: the runs it makes at once")
    memory: str = Field("4GB", pattern=r"^\d+(\.\d+)?\s*[KMGT]i?B$",
                        description="memory per worker job, e.g. 16GB")
    walltime: str | None = Field(None, pattern=r"^(\d+-)?\d+(:\d{2}){0,2}$",
                                 description="time limit per worker job, e.g. 02:00:00")
    jobs: int = Field(1, ge=1, description="most worker jobs at once")
    minimum_jobs: int = Field(0, ge=0, description="worker jobs kept while runs remain")
    job_extra: list[str] = Field(default_factory=list, description="more scheduler "
                                 "directives, e.g. ['--qos=low'] (Slurm's #SBATCH lines)")
    prologue: list[str] = Field(default_factory=list, description="shell lines a job runs "
                                "before its worker starts (module load …, a venv's activate)")
    python: str | None = Field(None, description="the nodes' Python (default: this one)")


class StudyFile(Strict):
    """A sfm-doe study: the design, the SfM settings, the analyses."""

    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$", description="study name (used in file names)")
    description: str | None = None
    output: str | None = Field(None, description="output folder, relative to the study file")
    seed: int = 0
    replicates: int = Field(1, ge=1, description="runs per cell, each with its own seed")
    sets: dict[str, ImageSetSpec]
    factors: dict[str, Union[FactorSpec, list[LevelSpec]]]
    constraints: list[ConstraintSpec] = Field(default_factory=list)
    sfm: dict[str, Any] = Field(default_factory=dict, description="pycolmap options by group")
    analyses: list[AnalysisSpec] = Field(default_factory=list)
    selection: SelectionSpec = Field(default_factory=SelectionSpec)
    reconstruction: ReconstructionSpec = Field(default_factory=ReconstructionSpec)
    timeout_s: float | None = Field(None, gt=0, description="per-run time limit in seconds")
    design: DesignSpec = Field(default_factory=DesignSpec)
    augment: list[dict[str, Scalar]] = Field(
        default_factory=list, description="cells added to the design by `doe augment`")
    min_free_gb: float | None = Field(None, ge=0, description="free space the output's file "
                                      "system must have before runs start (GB)")
    cluster: ClusterSpec = Field(default_factory=ClusterSpec, description="worker jobs on a "
                                 "batch scheduler (doe run --backend slurm)")
