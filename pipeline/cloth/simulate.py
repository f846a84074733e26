"""One piece of cloth stepped against one collider (a static or moving triangle mesh) by newton's Style3D solver.

The collider is a newton mesh shape whose points are rewritten every substep: a moving body is a deforming mesh
(its vertices interpolated between frames) with its per-vertex velocities set, so friction drags the cloth along
with the skin instead of holding it still. Contact with the collider is newton's particle-mesh soft contact;
cloth-cloth contact is Style3D's own (vertex-face, edge-edge, untangling).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.cloth.engine import init_engine
from pipeline.cloth.fabrics import Fabric
from pipeline.cloth.piece import ClothPiece

GRAVITY_M_S2 = 9.81


def edge_bend_scale(piece: ClothPiece) -> np.ndarray:
    """Per bending edge, in the order the engine builds them (newton's MeshAdjacency over the triangles it keeps:
    those with a positive rest area), the smaller ``piece.bend_scale`` of the edge's two triangles."""
    from newton.utils import MeshAdjacency

    rest = np.asarray(piece.rest_uv_m, dtype=np.float64)[np.asarray(piece.rest_faces)]
    e1, e2 = rest[:, 1] - rest[:, 0], rest[:, 2] - rest[:, 0]
    kept = np.flatnonzero(0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) > 0.0)
    scale = np.asarray(piece.bend_scale, dtype=np.float64)[kept]
    tris = np.asarray(MeshAdjacency(np.asarray(piece.faces)[kept]).edge_tri_indices, dtype=np.int64)
    other = np.where(tris[:, 1] >= 0, scale[np.maximum(tris[:, 1], 0)], np.inf)
    return np.minimum(scale[tris[:, 0]], other)


def _refuse_flat_start(piece: ClothPiece) -> None:
    """The engine keeps a triangle by its panel area, then drops one that starts with no area in 3D and counts its
    bending edges without it ("Expected N edge parameter values, got N + 2"): name the cause instead."""
    x = np.asarray(piece.vertices_m, dtype=np.float64)[np.asarray(piece.faces)]
    rest = np.asarray(piece.rest_uv_m, dtype=np.float64)[np.asarray(piece.rest_faces)]
    e1, e2 = rest[:, 1] - rest[:, 0], rest[:, 2] - rest[:, 0]
    in_panel = 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) > 0.0
    flat = in_panel & ~np.any(np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]) != 0.0, axis=1)
    if flat.any():
        raise ValueError(f"cloth: {int(flat.sum())} triangles start with no area (their vertices placed on one "
                         f"point or line), e.g. face {int(np.flatnonzero(flat)[0])}")


@dataclass(frozen=True)
class Schedule:
    """How finely time is cut. Defaults: 24 fps animation, 8 substeps of 5.2 ms, 4 solver iterations each."""

    fps: float = 24.0
    substeps: int = 8
    iterations: int = 4
    linear_iterations: int = 10
    contact_stiffness_n_m: float = 1.0e3
    """Penalty stiffness of cloth-collider contact; with the implicit step it is stable far above this."""
    contact_damping: float = 1.0e-5
    contact_radius_m: float = 3.0e-3
    """Particle radius: the cloth rests this far from the collider's surface."""
    contact_gap_m: float = 5.0e-3
    """Extra detection distance so a contact is seen a substep before it is needed."""

    @property
    def dt_s(self) -> float:
        return 1.0 / (self.fps * self.substeps)


@dataclass(frozen=True)
class SimSnapshot:
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    collider_m: np.ndarray


class ClothSim:
    """Cloth + collider in one newton model; ``advance`` moves the collider to a target over one frame."""

    def __init__(
        self,
        piece: ClothPiece,
        fabric: Fabric,
        collider_m: np.ndarray | None,
        collider_faces: np.ndarray | None,
        schedule: Schedule = Schedule(),
        collider_bounds_m: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        self.device = init_engine()  # before newton's import, so warp starts with our cache and quiet
        import newton
        import warp as wp
        from newton.solvers import SolverStyle3D, style3d

        self.schedule = schedule
        self._wp = wp
        _refuse_flat_start(piece)
        builder = newton.ModelBuilder(up_axis=newton.Axis.Y, gravity=(0.0, -GRAVITY_M_S2, 0.0))
        SolverStyle3D.register_custom_attributes(builder)
        bend_warp, bend_weft = fabric.bending_n_m()
        bending = wp.vec3(bend_weft, bend_warp, 0.5 * (bend_warp + bend_weft))
        if piece.bend_scale is not None:
            bending = [wp.vec3(*(float(k) * np.array(bending))) for k in edge_bend_scale(piece)]
        stretch = wp.vec3(fabric.stretch_weft_n_m, fabric.stretch_warp_n_m, fabric.shear_n_m)
        if piece.stretch_scale is not None:
            stretch = [wp.vec3(*(float(k) * np.array(stretch))) for k in piece.stretch_scale]
        style3d.add_cloth_mesh(
            builder,
            pos=wp.vec3(0.0, 0.0, 0.0),
            rot=wp.quat_identity(),
            vel=wp.vec3(0.0, 0.0, 0.0),
            vertices=np.asarray(piece.vertices_m, dtype=np.float64).tolist(),
            indices=np.asarray(piece.faces).ravel().tolist(),
            density=fabric.areal_density_kg_m2,
            panel_verts=np.asarray(piece.rest_uv_m, dtype=np.float64).tolist(),
            panel_indices=np.asarray(piece.rest_faces).ravel().tolist(),
            # (U = weft, V = warp, shear); a fold line along U bends the warp (see add_cloth_mesh's angle weights)
            tri_aniso_ke=stretch,
            edge_aniso_ke=bending,
            particle_radius=schedule.contact_radius_m,
        )
        if builder.particle_count != len(piece.vertices_m):
            raise ValueError("cloth: the engine dropped vertices (degenerate rest triangles?)")
        self._collider = None
        if collider_m is not None:
            self._collider = newton.Mesh(np.asarray(collider_m, dtype=np.float32),
                                         np.asarray(collider_faces).ravel(), compute_inertia=False)
            builder.add_shape_mesh(body=-1, mesh=self._collider,
                                   cfg=newton.ModelBuilder.ShapeConfig(mu=fabric.friction, has_shape_collision=False))
        self.model = builder.finalize(device=self.device)
        if piece.contact_radius_m is not None:  # the particle-shape contact reads each particle's own radius
            self.model.particle_radius.assign(np.asarray(piece.contact_radius_m, dtype=np.float32))
        self.model.soft_contact_ke = schedule.contact_stiffness_n_m
        self.model.soft_contact_kd = schedule.contact_damping
        self.model.soft_contact_mu = fabric.friction
        if collider_bounds_m is not None and self._collider is not None:
            # the broad phase culls by the shape's finalize-time box: widen it to every frame's body
            lower, upper = collider_bounds_m
            self.model.shape_collision_aabb_lower.assign(np.asarray([lower], dtype=np.float32))
            self.model.shape_collision_aabb_upper.assign(np.asarray([upper], dtype=np.float32))
        self.solver = SolverStyle3D(self.model, config=SolverStyle3D.Config(
            iterations=schedule.iterations, linear_iterations=schedule.linear_iterations))
        self.state, self._next = self.model.state(), self.model.state()
        self.control = self.model.control()
        self.pipeline = newton.CollisionPipeline(self.model, soft_contact_gap=schedule.contact_gap_m)
        self.contacts = self.pipeline.contacts()
        self.collider_m = np.zeros((0, 3)) if collider_m is None else np.asarray(collider_m, dtype=np.float64).copy()

    def set_gravity(self, on: bool) -> None:
        """Gravity on or off (sewing pulls panels together weightless, as garment CAD tools do)."""
        self.model.set_gravity((0.0, -GRAVITY_M_S2 if on else 0.0, 0.0))

    def set_positions(self, positions_m: np.ndarray) -> None:
        """Move the cloth without giving it velocity (the solver takes the next step's start from here)."""
        self.state.particle_q.assign(np.asarray(positions_m, dtype=np.float32))

    def positions(self) -> np.ndarray:
        return self.state.particle_q.numpy().astype(np.float64)

    def velocities(self) -> np.ndarray:
        return self.state.particle_qd.numpy().astype(np.float64)

    def snapshot(self) -> SimSnapshot:
        return SimSnapshot(self.positions(), self.velocities(), self.collider_m.copy())

    def restore(self, snap: SimSnapshot) -> None:
        self.state.particle_q.assign(snap.positions_m.astype(np.float32))
        self.state.particle_qd.assign(snap.velocities_m_s.astype(np.float32))
        self._move_collider(snap.collider_m, np.zeros_like(snap.collider_m))

    def stop(self) -> None:
        """Zero the cloth's velocities (a settled rest state starts the motion at rest)."""
        self.state.particle_qd.zero_()

    def _move_collider(self, points_m: np.ndarray, velocity_m_s: np.ndarray) -> None:
        if self._collider is None:
            return
        mesh = self._collider.mesh
        mesh.points.assign(points_m.astype(np.float32))
        mesh.velocities.assign(velocity_m_s.astype(np.float32))
        mesh.refit()
        self.collider_m = np.asarray(points_m, dtype=np.float64)

    def advance(self, collider_target_m: np.ndarray | None = None, substeps: int | None = None) -> None:
        """One frame: ``substeps`` solver steps while the collider moves linearly to ``collider_target_m``."""
        n = substeps or self.schedule.substeps
        dt = 1.0 / (self.schedule.fps * n)
        start = self.collider_m
        target = start if collider_target_m is None else np.asarray(collider_target_m, dtype=np.float64)
        velocity = (target - start) * self.schedule.fps
        moving = collider_target_m is not None and bool(np.any(target != start))
        if self.solver.collision is not None:
            self.solver.rebuild_bvh(self.state)
        for k in range(1, n + 1):
            if moving:
                self._move_collider(start + (target - start) * (k / n), velocity)
            self.pipeline.collide(self.state, self.contacts)
            self.state.clear_forces()
            self.solver.step(self.state, self._next, self.control, self.contacts, dt)
            self.state, self._next = self._next, self.state
        if moving:
            self._move_collider(target, np.zeros_like(target))
