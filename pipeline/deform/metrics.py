"""Surface accuracy figures: Chamfer distance and normal consistency between two meshes, by surface sampling."""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import cKDTree


def _samples(verts: np.ndarray, faces: np.ndarray, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    mesh = trimesh.Trimesh(verts, faces, process=False)
    points, face_index = trimesh.sample.sample_surface(mesh, count, seed=seed)
    return np.asarray(points), np.asarray(mesh.face_normals[face_index])


def surface_distance(
    verts_a: np.ndarray,
    faces_a: np.ndarray,
    verts_b: np.ndarray,
    faces_b: np.ndarray,
    count: int = 20000,
    seed: int = 0,
) -> dict[str, float]:
    """Symmetric Chamfer distance (mean of both directions' mean nearest-sample distance, metres) and normal
    consistency (mean ``|cos|`` between each sample's normal and its nearest neighbour's, both directions)."""
    pa, na = _samples(verts_a, faces_a, count, seed)
    pb, nb = _samples(verts_b, faces_b, count, seed + 1)
    dist_ab, idx_ab = cKDTree(pb).query(pa)
    dist_ba, idx_ba = cKDTree(pa).query(pb)
    chamfer = 0.5 * (dist_ab.mean() + dist_ba.mean())
    nc = 0.5 * (np.abs((na * nb[idx_ab]).sum(1)).mean() + np.abs((nb * na[idx_ba]).sum(1)).mean())
    return {"chamfer_m": float(chamfer), "normal_consistency": float(nc)}


def loop_perimeter(verts: np.ndarray, loop: np.ndarray) -> float:
    """Length of a closed vertex loop (mesh units)."""
    ring = verts[loop]
    return float(np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1).sum())


def mask_iou(a: np.ndarray, b: np.ndarray) -> float:
    """Intersection over union of two boolean masks of one shape (1.0 when both are empty)."""
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 1.0


def _spacing(verts: np.ndarray, faces: np.ndarray, count: int) -> float:
    """Typical distance between ``count`` area samples of a mesh."""
    return float(np.sqrt(trimesh.Trimesh(verts, faces, process=False).area / max(count, 1)))


def _to_surface(points: np.ndarray, samples: np.ndarray, normals: np.ndarray, slack_m: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Distance from each point to the surface ``samples`` stand for (see ``distance_to_truth``), and the index of
    the nearest sample."""
    _, idx = cKDTree(samples).query(points)
    offset = points - samples[idx]
    along = np.abs((offset * normals[idx]).sum(1))
    across = np.sqrt(np.maximum((offset**2).sum(1) - along**2, 0.0))
    return np.hypot(along, np.maximum(across - slack_m, 0.0)), idx


def distance_to_truth(
    verts: np.ndarray, faces: np.ndarray, truth_verts: np.ndarray, truth_faces: np.ndarray, count: int = 20000,
    seed: int = 0, reference_count: int = 200_000,
) -> dict[str, float]:
    """A mesh scored against a truth surface, in the units the issue asks for: Chamfer in millimetres (each
    direction's mean distance and their mean) and the mean angle in degrees between a point's face normal and the
    nearest point's on the other surface (orientation ignored, both directions).

    Each direction queries ``count`` area-sampled points against ``reference_count`` samples of the other surface,
    and measures to the nearest sample's tangent plane, allowing a tangential slack of one sample spacing (beyond
    it, past an open edge, the tangential distance counts): two coincident surfaces sampled alike would otherwise
    read about half their sample spacing apart (2-3 mm at 20k samples on a garment, as much as the relief scored).
    """
    pa, na = _samples(verts, faces, count, seed)
    pb, nb = _samples(truth_verts, truth_faces, count, seed + 1)
    ref_a, ref_na = _samples(verts, faces, reference_count, seed + 2)
    ref_b, ref_nb = _samples(truth_verts, truth_faces, reference_count, seed + 3)
    dist_ab, idx_ab = _to_surface(pa, ref_b, ref_nb, _spacing(truth_verts, truth_faces, reference_count))
    dist_ba, idx_ba = _to_surface(pb, ref_a, ref_na, _spacing(verts, faces, reference_count))
    angle_ab = np.degrees(np.arccos(np.clip(np.abs((na * ref_nb[idx_ab]).sum(1)), 0.0, 1.0)))
    angle_ba = np.degrees(np.arccos(np.clip(np.abs((nb * ref_na[idx_ba]).sum(1)), 0.0, 1.0)))
    return {
        "chamfer_mm": round(float(0.5 * (dist_ab.mean() + dist_ba.mean())) * 1e3, 3),
        "to_truth_mm": round(float(dist_ab.mean()) * 1e3, 3),
        "from_truth_mm": round(float(dist_ba.mean()) * 1e3, 3),
        "normal_angle_deg": round(float(0.5 * (angle_ab.mean() + angle_ba.mean())), 3),
    }
