"""Drape a garment on an anny body and play a motion: fit (PBD), settle, simulate (IPC), check every frame."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pipeline.body.shape import BodyShape
from pipeline.drape.checks import garment_body_crossings, garment_self_crossings
from pipeline.drape.contact import ContactScene
from pipeline.drape.elastic import ClothElasticity, ClothMaterial, build_rest
from pipeline.drape.fit import FitConfig, pbd_fit, transfer_to_body
from pipeline.drape.motion import DEFAULT_SECONDS, frame_times, motion_rotations
from pipeline.drape.solver import ClothSolver, SolverConfig
from pipeline.errors import InvalidInput

ProgressFn = Callable[[float, str], None]


@dataclass(frozen=True)
class DrapeConfig:
    """How a drape is run. Defaults suit 2 CPU cores; the paper's physical parameters were "manually selected" and
    not published, so ours are cloth-like values (cotton ~0.2 kg/m^2)."""

    fps: float = 12.0
    """Frames per second of animation.glb."""
    substeps: int = 2
    """Simulation steps per frame."""
    settle_steps: int = 12
    """Steps under gravity on the still body before the motion starts (the draped rest state)."""
    body_faces: int = 6000
    """Triangles of the decimated body used for contact (and shown in the outputs)."""
    density_kg_m2: float = 0.2
    tightness: float = 1.0
    """Scale of the garment's rest shape: < 1 fits tighter (paper: 'adjustments in the scale of the pose')."""
    material: ClothMaterial = field(default_factory=ClothMaterial)
    solver: SolverConfig = field(default_factory=SolverConfig)
    fit: FitConfig = field(default_factory=FitConfig)
    distance_report_m: float = 0.02
    """Radius within which the minimum garment distance is reported."""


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


def _frame_check(scene, elastic, garment_faces, body_faces, x, body, radius_m) -> dict[str, Any]:
    return {
        "garment_body_intersections": garment_body_crossings(x, garment_faces, body, body_faces),
        "garment_self_intersections": garment_self_crossings(x, garment_faces),
        "min_distance_m": round(scene.minimum_distance(x, body, radius_m), 7),
        "max_stretch": round(elastic.max_stretch(x), 5),
    }


def _check_garment(vertices: np.ndarray, faces: np.ndarray) -> None:
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) < 3 or not np.all(np.isfinite(vertices)):
        raise InvalidInput("garment: expected a triangle mesh with finite [N, 3] vertices", field="garment")
    if faces.ndim != 2 or faces.shape[1] != 3 or len(faces) == 0 or faces.min() < 0 or faces.max() >= len(vertices):
        raise InvalidInput("garment: expected [T, 3] triangle indices into its vertices", field="garment")


def drape_garment(
    garment_m: np.ndarray,
    garment_faces: np.ndarray,
    request: DrapeRequest,
    config: DrapeConfig = DrapeConfig(),
    progress: ProgressFn | None = None,
) -> DrapeResult:
    """Fit ``garment_m`` [N, 3] (made for ``request.made_for``) on the target body, settle it, run the motion."""
    from pipeline.body.pose import bone_labels, make_proxy, pose_body

    report = progress or (lambda fraction, message: None)
    garment_m = np.asarray(garment_m, dtype=np.float64)
    garment_faces = np.asarray(garment_faces, dtype=np.int64)
    _check_garment(garment_m, garment_faces)
    labels = bone_labels()
    target_shape = request.shape or request.made_for
    rotations = motion_rotations(request.motion, labels, config.fps, request.seconds, request.pose)
    frames_full = pose_body(rotations, target_shape)
    proxy = make_proxy(frames_full.vertices_m[0], frames_full.faces, config.body_faces)
    body_frames = proxy.apply(frames_full.vertices_m)
    report(0.05, "body posed")

    placed = garment_m
    if request.shape is not None and request.shape != request.made_for:
        source = proxy.apply(pose_body(np.zeros((1, len(labels), 3)), request.made_for).vertices_m)[0]
        placed = transfer_to_body(garment_m, source, body_frames[0], proxy.faces)
    fitted, unresolved = pbd_fit(placed, garment_faces, body_frames[0], proxy.faces, config.fit)
    scene = ContactScene.build(fitted, garment_faces, body_frames[0], proxy.faces, config.solver.dhat_m)
    if unresolved or scene.has_intersections(fitted, body_frames[0]):
        raise InvalidInput(
            "garment: could not be fitted on the body without intersections (is it made for this body?)",
            field="garment",
        )
    report(0.1, "fitted")

    elastic = ClothElasticity(build_rest(garment_m, garment_faces, config.density_kg_m2, config.tightness), config.material)
    solver = ClothSolver(elastic, scene, fitted, body_frames[0], config.solver)
    h = 1.0 / (config.fps * config.substeps)
    for k in range(config.settle_steps):
        solver.step(body_frames[0], h)
        report(0.1 + 0.2 * (k + 1) / config.settle_steps, "settling")
    solver.v[:] = 0.0
    rest_garment = solver.x.copy()

    times = frame_times(config.fps, request.seconds if request.seconds is not None else DEFAULT_SECONDS[request.motion])
    garment_frames = [rest_garment]
    shown_body = [body_frames[0]]
    metrics = [_frame_check(scene, elastic, garment_faces, proxy.faces, rest_garment, body_frames[0], config.distance_report_m)]
    lag_m = 0.0
    newton_total = 0
    for f in range(1, len(times)):
        for s in range(1, config.substeps + 1):
            target = body_frames[f - 1] + (body_frames[f] - body_frames[f - 1]) * (s / config.substeps)
            step = solver.step(target, h)
            newton_total += step.newton_iterations
        lag_m = max(lag_m, float(np.abs(solver.body - body_frames[f]).max()))
        garment_frames.append(solver.x.copy())
        shown_body.append(solver.body.copy())
        metrics.append(_frame_check(scene, elastic, garment_faces, proxy.faces, solver.x, solver.body, config.distance_report_m))
        report(0.3 + 0.7 * f / (len(times) - 1), f"frame {f}/{len(times) - 1}")

    summary = {
        "frames": len(times),
        "garment_vertices": len(garment_m),
        "body_vertices": len(body_frames[0]),
        "max_garment_body_intersections": max(m["garment_body_intersections"] for m in metrics),
        "max_garment_self_intersections": max(m["garment_self_intersections"] for m in metrics),
        "min_distance_m": min(m["min_distance_m"] for m in metrics),
        "max_stretch": max(m["max_stretch"] for m in metrics),
        "body_lag_m": round(lag_m, 6),
        "newton_iterations": newton_total,
    }
    return DrapeResult(
        garment_faces=garment_faces,
        body_faces=proxy.faces,
        rest_garment_m=rest_garment,
        rest_body_m=body_frames[0],
        garment_frames_m=np.stack(garment_frames),
        body_frames_m=np.stack(shown_body),
        times_s=times,
        frame_metrics=metrics,
        summary=summary,
    )

