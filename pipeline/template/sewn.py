"""The template stage's pattern route: design from the spec, pattern cut for the body, sewn on the cloth engine,
written with the pattern's own files."""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pipeline.parse.spec import GarmentSpec
from pipeline.presets import TemplateConfig
from pipeline.template.openings import Opening, TemplateError

if TYPE_CHECKING:
    from pipeline.pattern.design import GarmentDesign
    from pipeline.pattern.sewing import PatternSewConfig

PANELS_NAME = "template.panels.npz"
"""Per-vertex panel index and per-face-corner pattern coordinates (metres) of a sewn template."""
PANEL_STRETCH_KEY = "panel_stretch_scale"
"""``template.panels.npz``'s [panels] stretch stiffness multiples (``pipeline.pattern.sewing.interfacing_scale``)."""
FACE_BEND_KEY = "face_bend_scale"
"""``template.panels.npz``'s [faces] bending stiffness multiples: ``pipeline.pattern.sewing.CREASE_BEND_SCALE`` on the
lapels' and fall collar's pressed creases (``crease_scale``), else 1. A file from before it has none: 1 everywhere."""


@dataclass
class SewnTemplate:
    vertices: np.ndarray
    faces: np.ndarray
    openings: tuple[Opening, ...]
    pattern: object
    sewn: object
    metrics: dict


def _opening(label: str, loop: np.ndarray, vertices: np.ndarray) -> Opening:
    ring = vertices[loop]
    perimeter = float(np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1).sum())
    return Opening(label=label, loop=loop, perimeter_m=perimeter, center_m=ring.mean(axis=0))


def sew_template(spec: GarmentSpec, seed: int, config: TemplateConfig, body, progress=lambda f, m: None,
                 design: GarmentDesign | None = None,
                 sew_config: PatternSewConfig | None = None, use_cache: bool = True) -> SewnTemplate:
    """Cut, sew and settle the garment the spec asks for; raises TemplateError when the result fails a check.

    ``design``: the one spec.json keeps (the parse stage's); None builds it from the spec and the seed, as the
    parse stage does (a spec.json from before designs were kept, or a caller with a spec and no job).
    ``sew_config``: the cloth engine's settings (default ``PatternSewConfig()``); a garment that cannot be sewn
    against its decimated collider is sewn once more against ``retry_body_faces``.
    ``use_cache``: take the garment sewn before for the same inputs (``pipeline.template.sew_cache``; metrics
    ``sewn_from_cache``) and keep a new one; benchmarks that time the sewing turn it off."""
    from pipeline.pattern.design import design_from_spec
    from pipeline.pattern.sewing import PatternSewConfig
    from pipeline.template.sew_cache import load_sewn, sew_key, store_sewn

    if design is None:
        design = design_from_spec(spec, seed)
    sew_config = sew_config or PatternSewConfig()
    key = sew_key(design.to_dict(), spec.to_dict(), seed, config, sew_config, body.cache_key)
    kept = load_sewn(key) if use_cache else None
    if kept is not None:
        progress(0.85, "sewn before: the garment from the sewing cache")
        return dataclasses.replace(kept, metrics={**kept.metrics, "sewn_from_cache": True})
    template = _sew_and_check(spec, seed, config, body, progress, design, sew_config)
    if use_cache:
        store_sewn(key, template)
    return template


def sew_prompt(prompt: str, seed: int = 0, config: TemplateConfig | None = None, body=None) -> SewnTemplate:
    """The garment a job of ``prompt`` gets from its template stage (the draft preset's budget unless ``config``
    says otherwise, on the reference body unless ``body`` is given): for scripts and benchmarks that need a real
    garment without a job."""
    from pipeline.body import load_body
    from pipeline.parse.parser import parse_prompt

    return sew_template(parse_prompt(prompt), seed, config or TemplateConfig(), body or load_body())


def _sew_and_check(spec: GarmentSpec, seed: int, config: TemplateConfig, body, progress, design: GarmentDesign,
                   sew_config: PatternSewConfig) -> SewnTemplate:
    from pipeline.cloth.engine import announce_cold_start, init_engine, mark_warm
    from pipeline.cloth.fabrics import fabric_for
    from pipeline.cloth.sew import SewingFailed
    from pipeline.geometry.quality import min_angle_deg
    from pipeline.pattern.cut import cut_pattern
    from pipeline.pattern.sewing import STITCH_CLOSED_M, expected_openings, settled_stitch_gap_m, sew_pattern

    init_engine()
    announce_cold_start(lambda message: progress(0.02, message))
    pattern = cut_pattern(design, spec, body, seed)
    started = time.perf_counter()
    try:
        try:
            sewn = sew_pattern(pattern, body, fabric_for(spec.material), config.vertex_budget, sew_config,
                               progress=lambda f, m: progress(0.05 + 0.8 * f, m))
        except SewingFailed:
            sew_config = dataclasses.replace(sew_config, body_faces=sew_config.retry_body_faces)
            sewn = sew_pattern(pattern, body, fabric_for(spec.material), config.vertex_budget, sew_config,
                               progress=lambda f, m: progress(0.05 + 0.8 * f, f"{m} (again, on a finer body)"))
    except SewingFailed as exc:
        raise TemplateError(f"template: {exc}") from None
    except ValueError as exc:
        # the engine refusing the welded mesh (e.g. an edge it cannot pair) is this garment's failure, not the job's
        raise TemplateError(f"template: the cloth engine refused the sewn {pattern.kind}: {exc}") from None
    sew_s = time.perf_counter() - started
    mark_warm()
    g = sewn.garment
    openings = tuple(_opening(label, loop, g.vertices_m) for label, loop in sewn.openings)
    labels = sorted(o.label for o in openings)
    if labels != expected_openings(pattern):
        raise TemplateError(f"template: sewn {pattern.kind} has openings {labels}, expected {expected_openings(pattern)}")
    angle = min_angle_deg(g.vertices_m, g.faces)
    if angle < config.min_angle_deg:
        raise TemplateError(f"template: sewn {pattern.kind} kept a {angle:.1f} deg triangle (< {config.min_angle_deg})")
    gap_m = settled_stitch_gap_m(pattern, sewn)
    if gap_m > STITCH_CLOSED_M:
        raise TemplateError(f"template: sewn {pattern.kind} has a stitch {gap_m * 1000:.1f} mm open after settling "
                            f"(> {STITCH_CLOSED_M * 1000:g} mm)")
    if len(g.vertices_m) > config.vertex_budget:
        raise TemplateError(f"template: {len(g.vertices_m)} vertices exceed the budget of {config.vertex_budget}")
    check_one_clean_piece(pattern.kind, g.vertices_m, g.faces)
    metrics = {
        "method": "pattern",
        "kind": pattern.kind,
        "design": design.to_dict(),
        "panels": len(pattern.panels),
        "stitches": len(pattern.stitches),
        "placement_max_stitch_gap_m": round(float(g.max_stitch_gap_m), 5),
        "settled_max_stitch_gap_m": round(gap_m, 6),
        "sew_seconds": round(sew_s, 2),
        "sew_collider_faces": sew_config.body_faces,
        "sewn_from_cache": False,
    }
    return SewnTemplate(g.vertices_m, orient_outwards(body, g.vertices_m, g.faces), openings, pattern, sewn, metrics)


def orient_outwards(body, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Faces of an open garment wound so their normals point away from the body."""
    tri = vertices[faces]
    normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    centres = tri.mean(axis=1)
    away = centres - body.distance_query().closest_points(centres)
    return faces if np.sum(np.einsum("ij,ij->i", normals, away)) >= 0 else faces[:, ::-1].copy()


def check_one_clean_piece(kind: str, vertices_m: np.ndarray, faces: np.ndarray) -> None:
    """The garment as handed on, after the last moves the sewing makes (the lift off the body, the buttons and
    zip teeth raised): one connected piece with its boundary, crossing itself nowhere. The sweep of every kind x
    seed holds these (BENCHMARKS.md, Sewn templates); here a prompt outside it gets the same guarantee, or the
    stage falls back as on any other sewing failure."""
    from pipeline.geometry import is_connected_manifold_with_boundary, self_intersection_count

    if not is_connected_manifold_with_boundary(vertices_m, faces):
        raise TemplateError(f"template: sewn {kind} is not one connected piece with a boundary")
    crossings = self_intersection_count(vertices_m, faces)
    if crossings:
        raise TemplateError(f"template: sewn {kind} crosses itself ({crossings} intersecting face pairs)")


def template_bend_scale(template: SewnTemplate) -> np.ndarray:
    """[T] bending multiple of each template face, as the sewing's settle used it: the drape re-simulates the garment
    and, without the creases, springs the lapels open off the fronts (a notched blazer, draft, seed 0: lapel
    vertices 15-23 mm off the fronts at the median, 34-39 mm at most, after a 0.5 s walk; 7 and 16-17 mm with them)."""
    from pipeline.pattern.sewing import crease_scale

    g = template.sewn.garment
    creases = crease_scale(template.pattern, template.sewn.meshes, g.vertex_map, g.faces, g.face_panel)
    return np.ones(len(g.faces)) if creases is None else creases


def write_sewn_extras(folder: Path, template: SewnTemplate) -> list[str]:
    """template.panels.npz and the pattern files (json, svg, dxf, pdf); returns the names written."""
    from pipeline.body.cache import save_npz_atomic
    from pipeline.pattern.export import write_pattern_files
    from pipeline.pattern.sewing import interfacing_scale

    g = template.sewn.garment
    bend = template_bend_scale(template)
    # template.ply's faces may be the sewn faces wound the other way (orient_outwards): the corners' pattern
    # coordinates follow their corners
    face_uv_m = g.face_uv_m if np.array_equal(template.faces, g.faces) else g.face_uv_m[:, ::-1]
    buttons = [(i, b) for i, p in enumerate(template.pattern.panels) for b in p.buttons]
    save_npz_atomic(folder / PANELS_NAME, panel_id=g.panel_id.astype(np.int32), face_uv_m=face_uv_m.astype(np.float32),
                    face_panel=g.face_panel.astype(np.int32), panel_names=np.array([p.name for p in template.pattern.panels]),
                    **{PANEL_STRETCH_KEY: interfacing_scale(template.pattern).astype(np.float32),
                       FACE_BEND_KEY: bend.astype(np.float32)},
                    # where the guide paints the buttons the sewing raised (pipeline.guidance.embedded.details)
                    button_panel=np.array([i for i, _ in buttons], np.int32),
                    button_uv_m=np.array([(b.u_m, b.v_m) for _, b in buttons], np.float32).reshape(-1, 2),
                    button_radius_m=np.array([b.radius_m for _, b in buttons], np.float32))
    placements = {p.name: (m.uv_m, x) for p, m, x in zip(template.pattern.panels, template.sewn.meshes, template.sewn.placed_m)}
    return [PANELS_NAME, *write_pattern_files(template.pattern, folder, placements)]
