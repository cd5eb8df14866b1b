"""What a study file may name that the core layer does not define: enhancement methods, colour
channels and sources of generated image sets.

Fusion methods (FUSION levels) follow the same contract as enhancement methods, and so does
the RAW developer (RAW levels), with ``white_balances``: the white-balance modes a RAW level may
be named after.

The core layer validates a study before any work starts, but it sits below the packages that
define these things (`enhancement`, `scenes`), so it never imports them. They fill this registry
when they are imported, and the registry imports them the first time it is asked, through the
`sfm_doe.plugins` entry points that pyproject.toml declares (the standard Python plugin
mechanism: the dependency is written in the package metadata, not in core's code).

A study whose `design:` is not `full` needs a cell chooser (`doe.design.sequential` provides it):
``choose(study, cells) -> list of cells``, a subset of the candidate cells in their order.
A `space_filling` or `response_surface` design also chooses the values of the continuous
factors, before their levels exist: ``points(design, k) -> (n, k) array`` in coded units
(-1 .. +1 over each factor's range), one row per distinct design point.

Stereo techniques (TECH levels of a study over stereo sets, provided by `stereo`) follow the
same contract as enhancement methods, less `single_band` and `uses_set_reference`.

What core needs of a method (duck-typed; `enhancement.Method` is one):
``name``, ``version`` (part of every run id), ``single_band``, ``uses_set_reference``,
``resolve(params) -> dict`` (defaults overlaid) and ``validate(params)`` (ValueError naming the
parameter first).

The analysis layer also provides its model parser, so that an analysis' `model:` is checked
with the code that will fit it (registered by `analysis.design` on import, and lazily by the
command line, which does not import the analysis stack for every command).
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, Callable, Mapping

from .errors import DoeError

PLUGIN_GROUP = "sfm_doe.plugins"


@dataclass(frozen=True)
class SetSource:
    """A kind of image set that is generated from parameters instead of read from a folder.

    `validate(params) -> dict` normalises the parameters (ValueError naming the key first);
    `generate(folder, **params)` writes folder/images, folder/ground_truth and
    folder/scene.json; `version` changes whenever the same parameters give other bytes (it is
    part of the set's fingerprint, so of every run id).
    """

    kind: str
    version: str
    validate: Callable[[dict], dict]
    generate: Callable[..., Any]
    # sources with several generators: the version of the one these parameters use
    version_for: Callable[[dict], str] | None = None
    # True when sets made from these parameters hold focus stacks (folder/stacks/<view>/)
    holds_stacks: Callable[[dict], bool] | None = None
    # True when they hold a stereo rig's capture (folder/passive/, folder/active/)
    holds_stereo: Callable[[dict], bool] | None = None
    # the parameters the images depend on (None: all of them): those that only change how a
    # run reads the set (a tank's `calibration`) share one generated folder
    rendered_by: Callable[[dict], dict] | None = None

    def version_of(self, params: dict) -> str:
        return self.version_for(params) if self.version_for else self.version

    def stacks(self, params: dict) -> bool:
        return bool(self.holds_stacks and self.holds_stacks(params))

    def stereo(self, params: dict) -> bool:
        return bool(self.holds_stereo and self.holds_stereo(params))

    def rendered(self, params: dict) -> dict:
        return self.rendered_by(params) if self.rendered_by else params


@dataclass
class _Registry:
    methods: Mapping[str, Any] | None = None
    channels: tuple[str, ...] = ()
    set_sources: dict[str, SetSource] | None = None
    cell_chooser: Callable[[Any, list], list] | None = None
    design_points: Callable[[Any, int], Any] | None = None
    fusions: Mapping[str, Any] | None = None
    raw_developer: Any = None
    techniques: Mapping[str, Any] | None = None
    model_parser: Callable[[Any, list[str]], Any] | None = None
    loaded: bool = False


_REGISTRY = _Registry(set_sources={})


def provide_methods(methods: Mapping[str, Any], channels) -> None:
    """Called by `enhancement` on import: its live method table and its channel names."""
    _REGISTRY.methods, _REGISTRY.channels = methods, tuple(channels)


def provide_fusions(fusions: Mapping[str, Any]) -> None:
    """Called by `enhancement.fusion` on import: its live table of FUSION methods (the same
    contract as enhancement methods: name, version, resolve, validate)."""
    _REGISTRY.fusions = fusions


def provide_raw_developer(developer: Any) -> None:
    """Called by `enhancement.raw` on import: what develops camera RAW files (RAW levels)."""
    _REGISTRY.raw_developer = developer


def provide_techniques(techniques: Mapping[str, Any]) -> None:
    """Called by `stereo` on import: its table of stereo techniques (TECH levels)."""
    _REGISTRY.techniques = techniques


def provide_set_source(source: SetSource) -> None:
    """Called by a set-generating package (`scenes`) on import."""
    _REGISTRY.set_sources[source.kind] = source


def provide_cell_chooser(choose: Callable[[Any, list], list]) -> None:
    """Called by `doe.design.sequential` on import: picks a design's cells from the candidates."""
    _REGISTRY.cell_chooser = choose


def provide_design_points(points: Callable[[Any, int], Any]) -> None:
    """Called by `doe.design` on import: `points(design spec, k)` gives the coded points of a
    space-filling or response-surface design over k continuous factors (ValueError when that
    design cannot exist)."""
    _REGISTRY.design_points = points


def provide_model_parser(parse: Callable[[Any, list[str]], Any]) -> None:
    """`parse(model, factor names)` returns the model's terms or raises ValueError."""
    _REGISTRY.model_parser = parse


def model_parser() -> Callable[[Any, list[str]], Any] | None:
    """The analysis model parser, or None when no analysis package is wired in (then analysis
    models are checked when the report fits them)."""
    return _REGISTRY.model_parser


def _load_plugins() -> None:
    if _REGISTRY.loaded:
        return
    _REGISTRY.loaded = True
    for plugin in entry_points(group=PLUGIN_GROUP):
        plugin.load()


def _provided(get: Callable[[], Any], missing: str) -> Any:
    """What a plugin provides, loading the plugins the first time it is missing."""
    if get() is None:
        _load_plugins()
    if get() is None:
        raise DoeError(f"{missing}: install sfm-doe (pip install -e .) so that its plugins "
                       f"are found")
    return get()


def methods() -> Mapping[str, Any]:
    """Enhancement methods by EN level name."""
    return _provided(lambda: _REGISTRY.methods, "no enhancement methods are registered")


def fusions() -> Mapping[str, Any]:
    """Focus-stack fusion methods by FUSION level name."""
    return _provided(lambda: _REGISTRY.fusions, "no fusion methods are registered")


def raw_developer() -> Any:
    """The developer of camera RAW files (name, version, white_balances, resolve, validate)."""
    return _provided(lambda: _REGISTRY.raw_developer, "no RAW developer is registered")


def techniques() -> Mapping[str, Any]:
    """Stereo techniques by TECH level name (PASSIVE, ACTIVE)."""
    return _provided(lambda: _REGISTRY.techniques, "no stereo techniques are registered")


def channels() -> tuple[str, ...]:
    """Colour channel names a CH level may take (RGB first)."""
    methods()
    return _REGISTRY.channels


def set_source(kind: str) -> SetSource:
    """The generator of sets of this kind (``synthetic``)."""
    if kind not in _REGISTRY.set_sources:
        _load_plugins()
    if kind not in _REGISTRY.set_sources:
        raise DoeError(f"no source of {kind!r} image sets is registered: install sfm-doe "
                       f"(pip install -e .) so that its plugins are found")
    return _REGISTRY.set_sources[kind]


def cell_chooser() -> Callable[[Any, list], list]:
    """The function that picks the cells of a fractional or optimal design."""
    return _provided(lambda: _REGISTRY.cell_chooser, "no design chooser is registered")


def design_points() -> Callable[[Any, int], Any]:
    """The function that places a space-filling or response-surface design's points."""
    return _provided(lambda: _REGISTRY.design_points, "no design generator is registered")
