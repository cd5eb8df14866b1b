"""The final reconstruction, stage by stage: prepare → sparse → markers → dense → mesh → scale
→ gcp → texture → pictures.

Each stage is a function of the previous stage's files in the output folder; each is skipped
when its record carries the same key (see stages.py), so a run that was stopped, or repeated
with one option changed, redoes only what that change affects.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, replace
from pathlib import Path

from doe.core.errors import DoeError
from doe.core.markers import parse_markers
from doe.core.paths import RECONSTRUCTION, inside
from doe.core.schema import POISSON_DEPTH

from . import fusion
from .against import (against_config, against_folder, check_distinct, forget_record,
                      write_record)
from .blocks import densify_blocks
from .clean import MIN_SHARE, OUTLIERS, Cleaning, clean_dense, parse_outliers, parse_share
from .config import make_plan
from .control import read_control
from .decimate import DECIMATED, decimate_mesh, parse_target
from .markers import MARKERS_VERSION, check_control, run_markers
from .mesh import run_mesh
from .metric import bar_scale, write_gcp, write_metric
from .pictures import PICTURES, PICTURES_VERSION, write_pictures
from .prepare import prepare_collection
from .progress import StageBars, native_log
from .scale import parse_scale
from .sparse import run_sparse
from .stages import StageBook, stage_key, write_text_atomic
from .textured import TEXTURED, parse_texture_from, run_texture, texture_blocks


@dataclass
class Options:
    config: object = None          # None: the study's choice; "best"; "EN=…"; or a mapping
    sets: object = None            # None: the study's choice; "all"; "a,b"; or a list
    dense: str | None = None       # auto | patchmatch | cpu | none (None: the study's)
    mesh: bool | None = None
    trim: object = "auto"          # "auto" (reconstruct.trim) or COLMAP's density trim
    blocks: str = "all"            # all: dense models of every block; largest: block_1 only
    mesh_depth: int = POISSON_DEPTH
    scale: str | None = None
    markers: str | None = None     # "DICT:SIZE" (e.g. 4x4_50:0.10m): scale from marker sides
    gcp: Path | None = None        # CSV of marker id → x,y,z: the control points' frame
    outliers: object = OUTLIERS    # (neighbours, std ratio), "NB,STD" or None (reconstruct.clean)
    min_component: float = MIN_SHARE   # pieces of the cloud / mesh under this share go
    faces: object = None           # decimate to this many faces ("2M", 500000) …
    reduce: float | None = None    # … or to this share of them (0.25)
    texture: bool | None = None    # atlas, texture and exports (textured.py); None: the study's
    texture_from: str | None = None    # OR: the originals; chosen: the configuration's
    out: Path | None = None
    progress: bool = False
    against: object = None         # None: no baseline; "baseline"/""; or a configuration


def _resolved(study, options: Options) -> Options:
    """The options with the study's reconstruction section filling what the command left unset
    (a decimation target counts as one: --faces or --reduce replaces the study's either)."""
    spec = study.spec.reconstruction
    target = (options.faces, options.reduce) if (options.faces, options.reduce) != (None, None) \
        else (spec.faces, spec.reduce)
    gcp = options.gcp if options.gcp is not None else \
        (Path(study.file).resolve().parent / spec.gcp if spec.gcp else None)
    return replace(options, dense=options.dense or spec.dense,
                   mesh=spec.mesh if options.mesh is None else options.mesh,
                   scale=options.scale if options.scale is not None else spec.scale,
                   markers=options.markers or spec.markers, gcp=gcp,
                   faces=target[0], reduce=target[1],
                   texture=spec.texture if options.texture is None else options.texture,
                   texture_from=options.texture_from or spec.texture_from or "OR")


def _check(options: Options) -> str | None:
    """Fail on bad options before any work: the dense method, a mesh without a cloud, the bar."""
    method = None if options.dense == "none" else fusion.choose_method(options.dense)
    if options.mesh and method is None:
        raise DoeError("--mesh needs the dense cloud; drop --dense none")
    if options.scale:
        parse_scale(options.scale)
    if options.markers:
        markers = parse_markers(options.markers)
        if options.scale and markers.size is not None:
            raise DoeError("give --scale or a marker size (--markers DICT:SIZE), not both")
        check_control(markers, options.gcp)
    if options.gcp is not None:
        if not options.markers:
            raise DoeError("--gcp needs --markers DICT: the dictionary of the markers it names")
        read_control(Path(options.gcp))
    _cleaning(options)
    parse_target(options.faces, options.reduce)
    parse_texture_from(options.texture_from)
    if options.texture and not options.mesh:
        raise DoeError("--texture needs the mesh: add --mesh")
    return method


def _cleaning(options: Options) -> Cleaning:
    return Cleaning(parse_outliers(options.outliers), parse_share(options.min_component))


def reconstruct(study, options: Options | None = None) -> dict:
    """Build (or finish) the final model; returns the stage records and the output folder."""
    options = _resolved(study, options or Options())
    method = _check(options)
    plan = make_plan(study, options.config, options.sets)
    # the baseline's plan is made (and its levels validated) before the chosen model's work
    baseline = None if options.against is None else make_plan(
        study, against_config(study, options.against), options.sets)
    if baseline is not None:
        check_distinct(plan.levels, baseline.levels)
    out = Path(options.out) if options.out else inside(study.output,
                                                       f"{RECONSTRUCTION}/{plan.key}")
    out.mkdir(parents=True, exist_ok=True)
    write_text_atomic(out / "config.json", json.dumps(
        {"levels": plan.levels, "sets": plan.sets, "key": plan.key, "seed": plan.seed,
         "specs": {name: spec.to_dict() for name, spec in plan.specs.items()}},
        indent=1, default=str) + "\n")
    runner = _Runner(study, plan, out, StageBars(options.progress))
    with runner.bars, native_log(out / "reconstruct.log"):
        runner.run(method, options)
    result = {"out_dir": str(out), "stages": runner.records}
    if baseline is not None:
        result["against"] = _build_against(study, options, out, baseline)
    else:
        forget_record(out)
    return result


def _build_against(study, options: Options, out: Path, baseline) -> dict:
    """The baseline's final model, with the same options, in its own folder under OUT."""
    folder = against_folder(out, baseline.key)
    built = reconstruct(study, replace(options, config=baseline.levels, against=None,
                                       out=folder))
    write_record(out, baseline.levels, folder)
    return built


class _Runner:
    def __init__(self, study, plan, out: Path, bars: StageBars):
        self.study, self.plan, self.out, self.bars = study, plan, out, bars
        self.book, self.records = StageBook(out), {}

    def stage(self, name: str, key: str, outputs, total, work):
        """Run `work(advance)` unless the stage is done with this key; record its result."""
        if self.book.is_done(name, key, [self.out / o for o in outputs]):
            self.bars.skipped(name)
        else:
            start = time.perf_counter()
            with self.bars.stage(name, total) as advance:
                info = work(advance)
            self.book.mark_done(name, key, {**info, "seconds": time.perf_counter() - start})
        self.records[name] = self.book.record(name)
        return key

    def run(self, method: str | None, options: Options) -> None:
        plan, out = self.plan, self.out
        k_prep = self.stage("prepare", stage_key("prepare", plan=plan.key), ["images.json"],
                            len(plan.sets), self._prepare)
        manifest = json.loads((out / "images.json").read_text())
        k_sparse = self.stage("sparse", stage_key("sparse", prepare=k_prep),
                              ["sparse", "sparse.ply"], None,
                              lambda advance: run_sparse(out, manifest, self._sfm(), plan.seed,
                                                         out))
        k_markers = self._markers(k_sparse, options)
        k_dense = k_mesh = None
        cleaning = _cleaning(options)
        masks = out / "masks" if manifest.get("masks") else None   # prepare wrote them there
        masked = {"masks": True} if masks else {}   # keys of runs without masks unchanged
        if method is not None:
            k_dense = self.stage(
                "dense", stage_key("dense", sparse=k_sparse, method=method,
                                   fusion=fusion.METHODS[method].FUSION, **masked),
                ["dense.ply"], self.records["sparse"]["registered"] + 1,
                lambda advance: fusion.run_dense(method, out / "sparse", out, out, advance,
                                                 masks=masks))
            # dense.ply is the cleaned cloud from here on: what follows keys on the cleaning
            k_dense = self.stage("clean", stage_key("clean", dense=k_dense,
                                                    cleaning=repr(cleaning)),
                                 ["dense.ply"], None, lambda advance: clean_dense(out, cleaning))
        if options.mesh:
            k_mesh = self.stage(
                "mesh", stage_key("mesh", dense=k_dense, trim=options.trim,
                                  depth=options.mesh_depth, min_component=cleaning.min_share),
                ["mesh.ply"], None,
                lambda advance: run_mesh(out / "dense.ply", out, trim=options.trim,
                                         depth=options.mesh_depth,
                                         min_component=cleaning.min_share))
            self._decimate(k_mesh, parse_target(options.faces, options.reduce))
        if method is not None and options.blocks == "all" and \
                len(self.records["sparse"].get("blocks", [])) > 1:
            self.stage("blocks", stage_key("blocks", sparse=k_sparse, method=method,
                                           mesh=bool(options.mesh), trim=options.trim,
                                           depth=options.mesh_depth, cleaning=repr(cleaning),
                                           **masked), ["blocks"], None,
                       lambda advance: densify_blocks(out, method, mesh=bool(options.mesh),
                                                      trim=options.trim,
                                                      depth=options.mesh_depth,
                                                      cleaning=cleaning, masks=masks))
        made = {"dense": k_dense is not None, "mesh": k_mesh is not None}
        if options.scale or (k_markers and "scale" in self.records["markers"]):
            self.stage("scale", stage_key("scale", sparse=k_sparse, dense=k_dense,
                                          mesh=k_mesh, bar=options.scale,
                                          **({"markers": k_markers} if k_markers else {})),
                       ["metric"], None,
                       lambda advance: write_metric(out, self._scale(manifest, options, made),
                                                    **made))
        if k_markers and "control" in self.records["markers"]:
            self.stage("gcp", stage_key("gcp", dense=k_dense, mesh=k_mesh, markers=k_markers),
                       ["gcp"], None, lambda advance: write_gcp(
                           out, self.records["markers"]["control"], **made))
        if options.texture and k_mesh is not None:
            self._texture(k_mesh, options.texture_from)
        if k_mesh is not None:
            self._pictures(k_mesh, options.texture)

    def _pictures(self, k_mesh: str, textured: bool) -> None:
        """pictures/: redone when the model drawn (mesh, decimation, texture, blocks) or the
        drawing changed. Blocks are drawn when this run made their models: blocks/ may hold
        an earlier run's (--blocks largest leaves them)."""
        keys = {name: (self.records.get(name) or {}).get("key")
                for name in ("decimate", "blocks") + (("texture",) if textured else ())}
        blocks = "blocks" in self.records
        self.stage("pictures", stage_key("pictures", mesh=k_mesh, textured=textured,
                                         version=PICTURES_VERSION, **keys), [PICTURES], None,
                   lambda advance: write_pictures(self.out, textured, blocks))

    def _texture(self, k_mesh: str, level: str) -> None:
        """textured/ (and its metric/, gcp/ copies; each block's in its folder): redone when
        the mesh, its decimation, the cloud, the blocks or a copy's transform changed."""
        keys = {name: (self.records.get(name) or {}).get("key")
                for name in ("decimate", "clean", "scale", "gcp", "blocks")}
        self.stage("texture", stage_key("texture", mesh=k_mesh, level=level, **keys),
                   [f"{TEXTURED}/model.obj"], None,
                   lambda advance: {**run_texture(self.out, level),
                                    "blocks": texture_blocks(self.out, level)})

    def _decimate(self, k_mesh: str, target) -> None:
        """mesh_decimated.ply, when a target is given; else none left from an earlier run."""
        if target is None:
            (self.out / DECIMATED).unlink(missing_ok=True)
            (self.out / "stages" / "decimate.json").unlink(missing_ok=True)
            return
        self.stage("decimate", stage_key("decimate", mesh=k_mesh, target=list(target)),
                   [DECIMATED], None, lambda advance: decimate_mesh(
                       self.out / "mesh.ply", self.out / DECIMATED, target))

    def _markers(self, k_sparse: str, options: Options) -> str | None:
        """The markers stage (after sparse: a control file naming an unseen marker fails
        before the dense stage); its key, or None without --markers."""
        if not options.markers:
            return None
        spec = parse_markers(options.markers)
        gcp = Path(options.gcp) if options.gcp else None
        key = stage_key("markers", sparse=k_sparse, markers=spec.text(),
                        version=MARKERS_VERSION, gcp=gcp.read_text() if gcp else None)
        return self.stage("markers", key, ["markers.json"], None,
                          lambda advance: run_markers(self.out, spec, gcp))

    def _scale(self, manifest: dict, options: Options, made: dict) -> dict:
        """The factor metric/ is scaled by: the typed bar's, or the marker sides' mean."""
        if options.scale:
            return bar_scale(self.out, manifest, options.scale, dense=made["dense"])
        return {"source": "markers", **self.records["markers"]["scale"]}

    def _prepare(self, advance) -> dict:
        manifest = prepare_collection(self.study, self.plan, self.out, advance)
        write_text_atomic(self.out / "images.json", json.dumps(manifest, indent=1) + "\n")
        return {"images": len(manifest["images"]), "sets": manifest["sets"]}

    def _sfm(self) -> dict:
        return next(iter(self.plan.specs.values())).sfm
