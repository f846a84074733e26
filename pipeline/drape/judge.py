"""The independent judge of every simulated frame: ``ipctk``'s intersection test and distances, exact counts.

The cloth engine (newton) never sees these checks; they are other code (ipctk's BVH intersection test and distance
queries, and the exact segment-triangle counts of ``checks``), so a frame the engine gets wrong cannot pass by
construction. ipctk answers whether anything crosses in ~20 ms for a 5k garment; the exact counts (seconds, a k-d
tree over every edge) are computed only for a frame ipctk finds crossing, to say how badly it fails.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import ipctk
import numpy as np

from pipeline.cloth.contact_check import cloth_solid_mesh, stacked
from pipeline.drape.checks import garment_body_crossings, garment_self_crossings, mesh_edges


@dataclass
class FrameJudge:
    """Garment + body as one ipctk collision mesh (garment vertices first); body-body pairs are ignored."""

    garment_faces: np.ndarray
    body_faces: np.ndarray
    rest_edges_m: np.ndarray
    """[E] rest length of each garment edge, for the stretch figure."""
    mesh: ipctk.CollisionMesh
    radius_m: float

    @classmethod
    def build(cls, garment_m, garment_faces, rest_edge_m, body_m, body_faces, radius_m: float) -> "FrameJudge":
        mesh = cloth_solid_mesh(garment_m, garment_faces, body_m, body_faces)
        return cls(np.asarray(garment_faces), np.asarray(body_faces), np.asarray(rest_edge_m), mesh, radius_m)

    def minimum_distance(self, garment_m: np.ndarray, body_m: np.ndarray) -> float:
        """Smallest garment-body or garment-garment distance under ``radius_m`` (``radius_m`` when none is closer)."""
        points = stacked(garment_m, body_m)
        found = ipctk.NormalCollisions()
        found.build(self.mesh, points, self.radius_m)
        if found.empty():
            return self.radius_m
        return float(np.sqrt(found.compute_minimum_distance(self.mesh, points)))  # ipctk reports it squared

    def crossings(self, garment_m: np.ndarray, body_m: np.ndarray) -> tuple[int, int]:
        """(garment-body, garment-self) crossing edges; (0, 0) straight from ipctk when nothing intersects."""
        if not ipctk.has_intersections(self.mesh, stacked(garment_m, body_m)):
            return 0, 0
        body = garment_body_crossings(garment_m, self.garment_faces, body_m, self.body_faces)
        own = garment_self_crossings(garment_m, self.garment_faces)
        # ipctk also flags a crossing the exact edge test can miss (an edge exactly in a face): count it once
        return (body, own) if body + own else (1, 0)

    def frame(self, garment_m: np.ndarray, body_m: np.ndarray) -> dict[str, Any]:
        edges = mesh_edges(self.garment_faces)
        length = np.linalg.norm(garment_m[edges[:, 1]] - garment_m[edges[:, 0]], axis=1)
        body_crossings, self_crossings = self.crossings(garment_m, body_m)
        return {
            "garment_body_intersections": body_crossings,
            "garment_self_intersections": self_crossings,
            "min_distance_m": round(self.minimum_distance(garment_m, body_m), 7),
            "max_stretch": round(float((length / self.rest_edges_m).max()), 5),
        }


def frame_passes(check: dict[str, Any]) -> bool:
    return (check["garment_body_intersections"] == 0 and check["garment_self_intersections"] == 0
            and check["min_distance_m"] > 0.0)
