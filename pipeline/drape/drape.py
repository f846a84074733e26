"""Drape a garment on an anny body and play a motion: fit, settle and animate on the cloth engine, judge each frame.

The garment is carried to the target body and pushed out of it (PBD, ``fit``), then simulated by newton's Style3D
solver (``pipeline.cloth``) against the posed body as a moving triangle collider: a settle on the still body gives
the draped rest state, then the motion plays. Every frame is checked by ``judge`` (exact crossings, ipctk
distances); a frame that fails is simulated again from the previous one with twice the substeps, and the drape
fails with a clear error when it still fails after ``max_refinements`` such tries. A frame's substeps come from the
motion (``motion_substeps``) and each vertex's contact radius from its edges and the body under it
(``contact_radius_m``), so that the engine can keep the cloth out of the body in the first try.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from pipeline.body.shape import BodyShape
from pipeline.cloth.engine import announce_cold_start, init_engine, mark_warm
from pipeline.geometry.normals import outward_faces
from pipeline.cloth.fabrics import fabric_for
from pipeline.cloth.contact_check import bump_clearance_m, ridge_clearance_m, ridge_turn_near
from pipeline.cloth.piece import piece_from_surface
from pipeline.cloth.simulate import ClothSim, Schedule
from pipeline.drape.checks import mesh_edges
from pipeline.drape.fit import FitConfig, pbd_fit, transfer_to_body
from pipeline.drape.judge import FrameJudge, frame_passes
from pipeline.drape.motion import DEFAULT_SECONDS, frame_times, motion_rotations
from pipeline.errors import InvalidInput, PipelineError

ProgressFn = Callable[[float, str], None]
COLLIDER_BOUNDS_PAD_M = 0.05
CONTACT_BODY_RADIUS_M = 0.012
"""Tightest convex radius of the body a draped garment rests on: the instep under a trouser hem, the ankle bones,
the fold of the armpit. With the engine's 3 mm everywhere, sewn trousers, jeans, a dress and a tiered maxi (draft,
edges ~2.5 cm) all failed their first settle frames with the body's edges through their triangles there."""
RIDGE_REACH_EDGES = 2.0
"""How far from a vertex (in its longest edges, plus its radius) a sharp edge of the body raises its contact radius:
one edge for the triangles around it, one more for the cloth sliding over the body through the motion."""


class DrapeFailed(PipelineError):
    """The simulation could not keep a frame free of intersections, even with finer time steps."""

    code = "drape_failed"


@dataclass(frozen=True)
class DrapeConfig:
    """How a drape is run. Fabric parameters come from ``pipeline.cloth.fabrics`` by the garment's material."""

    fps: float = 24.0
    """Frames per second of animation.glb."""
    substeps: int = 4
    """Solver steps per frame (4 at 24 fps: 10.4 ms), the least a frame gets: where the body moves faster than
    ``body_step_m`` a substep, a frame gets as many more as keep it under (``motion_substeps``); a frame the judge
    fails is re-run with twice its substeps, then four times."""
    body_step_m: float | None = None
    """The most the body near the garment may move in one substep; None: the engine's contact band, its 3 mm
    contact radius plus its 5 mm detection gap (``motion_substeps``)."""
    iterations: int = 12
    """Style3D non-linear iterations per substep. Drape fidelity follows the iterations per simulated second more
    than the step size: 4 x 12 drapes silk at a Cusick 51% for 0.98 s a 5k frame, 6 x 4 at 68% for 0.71 s, 12 x 2
    at 77% (BENCHMARKS.md, Cusick)."""
    linear_iterations: int = 5
    """PCG iterations per non-linear one: 10 or 30 drape no better than 5 and cost more."""
    settle_s: float = 0.5
    """Simulated seconds on the still body before the motion starts (the draped rest state)."""
    body_faces: int = 6000
    """Triangles of the decimated body used for contact (and shown in the outputs)."""
    tightness: float = 1.0
    """Scale of the garment's rest shape: < 1 fits tighter (paper: 'adjustments in the scale of the pose')."""
    material: str | None = None
    """Fabric name (``spec.json``'s material); cotton when unset."""
    max_refinements: int = 2
    """Times a failing frame is simulated again, each with twice the substeps, before the drape fails."""
    fit: FitConfig = field(default_factory=FitConfig)
    distance_report_m: float = 0.005
    """Radius within which the minimum garment distance is reported."""
    contact_radius_m: float | None = None
    """How far the cloth is kept from the body, one radius for every vertex; None: each vertex's own, from its
    longest edge (``contact_radius_m``)."""
    sharp_body_edges: bool = True
    """Raise each vertex's radius near the body's sharp edges (``contact_radius_m``); False: from its edges alone
    (the drape before session 11, which ``bench.drape_sewn`` compares against)."""

    def schedule(self) -> Schedule:
        return Schedule(fps=self.fps, substeps=self.substeps, iterations=self.iterations,
                        linear_iterations=self.linear_iterations)


def contact_radius_m(garment_m: np.ndarray, garment_faces: np.ndarray, config: DrapeConfig,
                     on_body: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """[N] each vertex's distance kept from the body: the config's one radius, or the height the body's tightest
    bump rises into the garment's longer edges (90th percentile), raised where the vertex's own longest edge needs
    more, and at least the engine's 3 mm. Both: a remeshed garment keeps a few long edges (2.7 cm at a trouser hem
    among 1 cm ones, where the instep came through), and the per-vertex figure alone let sewn trousers' walk cross
    the body where the 90th percentile alone had not.

    ``on_body`` (the garment's [N, 3] vertices where it rests, the body's [M, 3] vertices and [K, 3] faces): raised
    again where a sharper edge of the body than that bump lies within reach (``RIDGE_REACH_EDGES`` of the vertex's
    own longest edges) of the vertex, by ``ridge_clearance_m``. The collider is the decimated body, whose feet and
    hands are nearly boxes: a job's remeshed trousers settled their hem onto the back of the heel, where the proxy's
    vertical edge turns its faces by 80 degrees, and at walk frame 4 that edge rose through a hem triangle with a
    2.6 cm edge, its vertices each at their radius (6.6, 6.2 and 3.4 mm), at 4, 8 and 16 substeps alike; it rises
    8.4 mm into such an edge. Only the body within reach of where the vertex rests counts: the sharp hands and face
    do not raise a skirt's radius."""
    if config.contact_radius_m is not None:
        return np.full(len(garment_m), config.contact_radius_m)
    edges = mesh_edges(garment_faces)
    edge_len_m = np.linalg.norm(garment_m[edges[:, 1]] - garment_m[edges[:, 0]], axis=1)
    longest_m = np.full(len(garment_m), np.percentile(edge_len_m, 90))
    np.maximum.at(longest_m, edges[:, 0], edge_len_m)
    np.maximum.at(longest_m, edges[:, 1], edge_len_m)
    radius_m = np.maximum(Schedule().contact_radius_m, bump_clearance_m(longest_m, CONTACT_BODY_RADIUS_M))
    if on_body is not None and config.sharp_body_edges:
        resting_m, body_m, body_faces = on_body
        turn = ridge_turn_near(resting_m, RIDGE_REACH_EDGES * longest_m + radius_m, body_m, body_faces)
        radius_m = np.maximum(radius_m, ridge_clearance_m(longest_m, turn))
    return radius_m


def motion_substeps(body_frames_m: np.ndarray, near: np.ndarray, config: DrapeConfig) -> np.ndarray:
    """[F] solver steps for each frame of the motion (frame 0, the rest: ``config.substeps``): enough that no body
    vertex of ``near`` [M] (a mask) moves more than ``config.body_step_m`` in one substep between frames
    ``body_frames_m`` [F, M, 3], at least ``config.substeps``.

    The engine sees a contact only where a particle lies within its radius plus the detection gap of the collider
    at the start of a substep, and the collider moves linearly through the substeps of a frame: a body surface that
    moves more than that band in one substep can pass a particle it had not seen and carry it inside. A job's
    trousers at 4 substeps: every walk frame whose shins and feet moved more than 55 mm (14 mm a substep) crossed
    the cloth, 29-178 edges, a hem of 3 mm particles left inside the leg; 8 substeps (7-10 mm) kept nearly all of
    them clear. Choosing the steps from the motion beforehand costs fewer steps than failing and re-running such
    frames (whose failed try also pays the judge's exact crossing count, several seconds)."""
    step_m = config.body_step_m
    if step_m is None:
        schedule = config.schedule()
        step_m = schedule.contact_radius_m + schedule.contact_gap_m
    moved_m = np.linalg.norm(np.diff(body_frames_m[:, near], axis=0), axis=2).max(axis=1, initial=0.0)
    return np.concatenate([[config.substeps], np.maximum(config.substeps, np.ceil(moved_m / step_m))]).astype(int)


@dataclass(frozen=True)
class DrapeRequest:
    motion: str = "walk"
    seconds: float | None = None
    shape: BodyShape | None = None
    """Body to drape on (default: the body the garment was made for)."""
    made_for: BodyShape = field(default_factory=BodyShape)
    pose: Mapping[str, Any] | None = None


@dataclass
class DrapeResult:
    garment_faces: np.ndarray
    body_faces: np.ndarray
    rest_garment_m: np.ndarray
    """[N, 3] garment settled on the still body."""
    rest_body_m: np.ndarray
    garment_frames_m: np.ndarray
    """[F, N, 3] garment through the motion (frame 0 = rest)."""
    body_frames_m: np.ndarray
    times_s: np.ndarray
    frame_metrics: list[dict[str, Any]]
    summary: dict[str, Any]


def _check_garment(vertices: np.ndarray, faces: np.ndarray) -> None:
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) < 3 or not np.all(np.isfinite(vertices)):
        raise InvalidInput("garment: expected a triangle mesh with finite [N, 3] vertices", field="garment")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0 or faces.min() < 0 or faces.max() >= len(vertices):
        raise InvalidInput("garment: expected [T, 3] triangle indices into its vertices", field="garment")


def _face_multiple(scale: np.ndarray | None, n_faces: int, what: str) -> np.ndarray | None:
    """``scale`` as [T] float64 multiples of the fabric's ``what`` stiffness, checked: one positive per face."""
    if scale is None:
        return None
    scale = np.asarray(scale, dtype=np.float64)
    if scale.shape != (n_faces,) or not np.all(scale > 0):
        raise InvalidInput(f"garment: expected one positive {what} multiple per face ({n_faces}), "
                           f"got shape {scale.shape}", field="garment")
    return scale


def _bounds(frames_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    flat = frames_m.reshape(-1, 3)
    return flat.min(0) - COLLIDER_BOUNDS_PAD_M, flat.max(0) + COLLIDER_BOUNDS_PAD_M


class _CheckedRun:
    """The simulation plus its judge: each frame is advanced, judged, and re-simulated finer when it fails."""

    def __init__(self, sim: ClothSim, judge: FrameJudge, config: DrapeConfig) -> None:
        self.sim, self.judge, self.config = sim, judge, config
        self.refined_frames = 0
        self.max_substeps = config.substeps

    def frame(self, index: int, body_target_m: np.ndarray | None, body_now_m: np.ndarray,
              substeps: int | None = None) -> dict[str, Any]:
        snapshot = self.sim.snapshot()
        substeps = substeps or self.config.substeps
        for attempt in range(self.config.max_refinements + 1):
            self.sim.advance(body_target_m, substeps)
            check = self.judge.frame(self.sim.positions(), body_now_m)
            if frame_passes(check):
                if attempt:
                    self.refined_frames += 1
                self.max_substeps = max(self.max_substeps, substeps)
                return {**check, "substeps": substeps}
            self.sim.restore(snapshot)
            substeps *= 2
        raise DrapeFailed(
            f"drape: frame {index} kept {check['garment_body_intersections']} garment-body and "
            f"{check['garment_self_intersections']} self intersections after re-simulating it with up to "
            f"{substeps // 2} substeps (is the garment made for this body and pose?)",
            field="garment",
        )


def drape_garment(
    garment_m: np.ndarray,
    garment_faces: np.ndarray,
    request: DrapeRequest,
    config: DrapeConfig = DrapeConfig(),
    progress: ProgressFn | None = None,
    face_stretch_scale: np.ndarray | None = None,
    face_bend_scale: np.ndarray | None = None,
) -> DrapeResult:
    """Fit ``garment_m`` [N, 3] (made for ``request.made_for``) on the target body, settle it, run the motion.

    ``face_stretch_scale`` [T]: each face's multiple of the fabric's stretch stiffness (an interfaced waistband's),
    or None: the fabric's own everywhere. ``face_bend_scale`` [T]: each face's multiple of its bending stiffness (a
    lapel's or fall collar's pressed crease, ``pipeline.pattern.sewing.CREASE_BEND_SCALE``), or None: 1."""
    from pipeline.body.pose import bone_labels, make_proxy, pose_body

    report = progress or (lambda fraction, message: None)
    init_engine()
    garment_m = np.asarray(garment_m, dtype=np.float64)
    garment_faces = np.asarray(garment_faces, dtype=np.int64)
    _check_garment(garment_m, garment_faces)
    face_stretch_scale = _face_multiple(face_stretch_scale, len(garment_faces), "stretch")
    face_bend_scale = _face_multiple(face_bend_scale, len(garment_faces), "bending")
    fabric = fabric_for(config.material)
    labels = bone_labels()
    target_shape = request.shape or request.made_for
    rotations = motion_rotations(request.motion, labels, config.fps, request.seconds, request.pose)
    frames_full = pose_body(rotations, target_shape)
    proxy = make_proxy(frames_full.vertices_m[0], frames_full.faces, config.body_faces)
    body_frames = proxy.apply(frames_full.vertices_m)
    body_faces = outward_faces(body_frames[0], proxy.faces)
    report(0.05, "body posed")

    placed = garment_m
    if request.shape is not None and request.shape != request.made_for:
        source = proxy.apply(pose_body(np.zeros((1, len(labels), 3)), request.made_for).vertices_m)[0]
        placed = transfer_to_body(garment_m, source, body_frames[0], body_faces)
    # fitted to the fit's own clearance: pushed out to a wider contact radius at once, a garment's tight places (the
    # crotch, the armpits) could not be fitted at all; the engine moves them out in the first substeps
    fitted, unresolved = pbd_fit(placed, garment_faces, body_frames[0], body_faces, config.fit)
    radius_m = contact_radius_m(garment_m, garment_faces, config, (fitted, body_frames[0], body_faces))
    edges = mesh_edges(garment_faces)
    rest_edges = np.linalg.norm(garment_m[edges[:, 1]] - garment_m[edges[:, 0]], axis=1) * config.tightness
    judge = FrameJudge.build(fitted, garment_faces, rest_edges, body_frames[0], body_faces, config.distance_report_m)
    # Judged, not required to converge: the fit ends on a push-out, and a vertex in a crease of the body (a sewn
    # coat's, seed 1) can go on being pulled back by its edges for every round; the coat then passed the judge and
    # walked. What must hold before the engine starts is what every frame must: no crossing.
    if not frame_passes(judge.frame(fitted, body_frames[0])):
        raise InvalidInput(
            "garment: could not be fitted on the body without intersections (is it made for this body?)",
            field="garment",
        )
    report(0.1, "fitted")

    announce_cold_start(lambda message: report(0.1, message))
    piece = replace(piece_from_surface(garment_m, garment_faces, config.tightness), vertices_m=fitted,
                    stretch_scale=face_stretch_scale, bend_scale=face_bend_scale, contact_radius_m=radius_m)
    sim = ClothSim(piece, fabric, body_frames[0], body_faces, config.schedule(), _bounds(body_frames))
    run = _CheckedRun(sim, judge, config)
    settle_frames = max(1, int(round(config.settle_s * config.fps)))
    for k in range(settle_frames):
        check = run.frame(-settle_frames + k, None, body_frames[0])
        report(0.1 + 0.2 * (k + 1) / settle_frames, "settling")
    mark_warm()
    sim.stop()
    rest_garment = sim.positions()

    times = frame_times(config.fps, request.seconds if request.seconds is not None else DEFAULT_SECONDS[request.motion])
    garment_frames = [rest_garment]
    metrics = [check]
    lower, upper = _bounds(fitted[None])
    # the body the garment can meet: inside its box (with the collider's margin) at rest; a hand far from trousers
    # may move fast without costing them substeps
    near = np.all((body_frames[0] >= lower) & (body_frames[0] <= upper), axis=1)
    substeps = motion_substeps(body_frames[: len(times)], near, config)
    for f in range(1, len(times)):
        metrics.append(run.frame(f, body_frames[f], body_frames[f], int(substeps[f])))
        garment_frames.append(sim.positions())
        report(0.3 + 0.7 * f / (len(times) - 1), f"frame {f}/{len(times) - 1}")

    summary = {
        "frames": len(times),
        "fps": config.fps,
        "fabric": fabric.name,
        "garment_vertices": len(garment_m),
        "body_vertices": len(body_frames[0]),
        "max_garment_body_intersections": max(m["garment_body_intersections"] for m in metrics),
        "max_garment_self_intersections": max(m["garment_self_intersections"] for m in metrics),
        "min_distance_m": min(m["min_distance_m"] for m in metrics),
        "max_stretch": max(m["max_stretch"] for m in metrics),
        "interfaced_faces": 0 if face_stretch_scale is None else int(np.count_nonzero(face_stretch_scale != 1.0)),
        "creased_faces": 0 if face_bend_scale is None else int(np.count_nonzero(face_bend_scale != 1.0)),
        "contact_radius_m": {"median": round(float(np.median(radius_m)), 5), "max": round(float(radius_m.max()), 5)},
        "substeps": config.substeps,
        "motion_substeps_max": int(substeps.max()),
        "fit_unconverged_vertices": int(unresolved),
        "refined_frames": run.refined_frames,
        "max_substeps": run.max_substeps,
        "engine": f"newton Style3D ({sim.device})",
    }
    return DrapeResult(
        garment_faces=garment_faces,
        body_faces=body_faces,
        rest_garment_m=rest_garment,
        rest_body_m=body_frames[0],
        garment_frames_m=np.stack(garment_frames),
        body_frames_m=body_frames[: len(times)],
        times_s=times,
        frame_metrics=metrics,
        summary=summary,
    )
