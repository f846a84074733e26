"""Cutting the garment out of a capture: drop near-transparent and oversized Gaussians, isolated floaters, and keep
the biggest dense cluster that looks like a garment (not a floor, wall or table top, not a handful of specks).

Everything here works in the capture's own units (a trainer's scene scale is arbitrary), so every threshold is
relative: to the median Gaussian size, to the median spacing of neighbours, to the cluster's own extent.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from pipeline.errors import InvalidInput
from pipeline.guidance.capture.io import CAPTURE_FIELD


@dataclass(frozen=True)
class CropSettings:
    """Thresholds of the crop (the ``capture.*`` job options of the same names override them)."""

    min_opacity: float = 0.05
    """Gaussians fainter than this are floaters or the trainer's leftovers: they barely show in any view."""
    max_scale_ratio: float = 12.0
    """A Gaussian whose largest axis exceeds this many times the median largest axis is sky, wall or blur."""
    neighbours: int = 8
    """k of the k-nearest-neighbour spacing used for outlier removal and the cluster radius."""
    outlier_mads: float = 6.0
    """A Gaussian whose k-th neighbour is further than median + this many MADs of that distance is a floater."""
    cluster_radius_spacings: float = 2.5
    """Two Gaussians closer than this many median k-th-neighbour spacings belong to the same cluster."""
    min_cluster_share: float = 0.05
    """The garment's cluster holds at least this share of the Gaussians left after the filters."""
    min_cluster_gaussians: int = 200
    """... and at least this many (a garment at the coarsest useful capture)."""
    min_thickness_ratio: float = 0.08
    """A garment's thinnest principal extent is at least this share of its widest (a worn or hung garment is a
    shell around a body; a floor, wall or table top is flat)."""


@dataclass
class CropReport:
    """How many Gaussians each filter kept (for metrics.json) and which cluster was taken."""

    counts: dict[str, int] = field(default_factory=dict)
    clusters: int = 0
    chosen_cluster_share: float = 0.0
    thickness_ratio: float = 0.0

    def as_dict(self) -> dict[str, object]:
        return {"counts": dict(self.counts), "clusters": self.clusters,
                "chosen_cluster_share": round(self.chosen_cluster_share, 4),
                "thickness_ratio": round(self.thickness_ratio, 4)}


def principal_extents(points: np.ndarray) -> np.ndarray:
    """Extent of ``points`` along each principal axis, widest first (robust: 2nd to 98th percentile)."""
    centred = points - points.mean(0)
    _, _, axes = np.linalg.svd(centred[:: max(1, len(points) // 20000)], full_matrices=False)
    projected = centred @ axes.T
    lo, hi = np.percentile(projected, [2, 98], axis=0)
    return np.sort(hi - lo)[::-1]


def _kth_neighbour_distance(points: np.ndarray, k: int) -> np.ndarray:
    k = min(k, len(points) - 1)
    if k < 1:
        return np.zeros(len(points))
    distances, _ = cKDTree(points).query(points, k=k + 1)
    return distances[:, -1]


def _clusters(points: np.ndarray, radius: float) -> tuple[int, np.ndarray]:
    pairs = cKDTree(points).query_pairs(radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])),
                       shape=(len(points), len(points)))
    return connected_components(graph, directed=False)


def crop_garment(means: np.ndarray, scales: np.ndarray, opacities: np.ndarray,
                 settings: CropSettings = CropSettings()) -> tuple[np.ndarray, CropReport]:
    """Indices of the Gaussians that make up the garment, and a report; a scene without a garment-sized cluster
    is refused with an ``InvalidInput`` naming ``capture``."""
    report = CropReport()
    report.counts["input"] = len(means)
    keep = np.flatnonzero(opacities >= settings.min_opacity)
    report.counts["after_opacity"] = len(keep)
    if len(keep):
        largest = scales[keep].max(1)
        keep = keep[largest <= settings.max_scale_ratio * np.median(largest)]
    report.counts["after_scale"] = len(keep)
    if len(keep) < settings.min_cluster_gaussians:
        raise InvalidInput(
            f"{CAPTURE_FIELD}: only {len(keep)} of its {len(means)} Gaussians are opaque (>= "
            f"{settings.min_opacity}) and garment-sized; expected at least {settings.min_cluster_gaussians}",
            field=CAPTURE_FIELD)
    spacing = _kth_neighbour_distance(means[keep], settings.neighbours)
    median = float(np.median(spacing))
    mad = float(np.median(np.abs(spacing - median))) or median * 0.1
    keep = keep[spacing <= median + settings.outlier_mads * mad]
    report.counts["after_outliers"] = len(keep)
    count, labels = _clusters(means[keep], settings.cluster_radius_spacings * median)
    report.clusters = int(count)
    sizes = np.bincount(labels, minlength=count)
    rejected: list[str] = []
    for label in np.argsort(-sizes):
        size = int(sizes[label])
        share = size / len(keep)
        if size < settings.min_cluster_gaussians or share < settings.min_cluster_share:
            break  # clusters come biggest first: every later one is smaller still
        members = keep[labels == label]
        extents = principal_extents(means[members])
        thickness = float(extents[2] / max(extents[0], 1e-12))
        if thickness < settings.min_thickness_ratio:
            rejected.append(f"{size} Gaussians, flat ({thickness:.3f} thick for its width)")
            continue
        report.counts["garment"] = size
        report.chosen_cluster_share, report.thickness_ratio = share, thickness
        return members, report
    why = "; ".join(rejected) if rejected else (
        f"the biggest of {count} clusters holds {int(sizes.max())} of {len(keep)} Gaussians")
    raise InvalidInput(
        f"{CAPTURE_FIELD}: no garment-sized object in the scene (expected a dense cluster of at least "
        f"{settings.min_cluster_gaussians} Gaussians and {settings.min_cluster_share:.0%} of the scene, not flat; "
        f"{why})", field=CAPTURE_FIELD)
