"""Putting a capture on the body: a similarity (scale, rotation, translation) from the capture's frame to the
template's, which the prompt's garment kind already placed on the body.

A capture comes in its trainer's frame: any up axis (COLMAP's is -Y, many apps' +Z), any scale, any origin. The
rotation is found by trying the 24 proper axis matchings of the capture's and the template's principal frames
(or, with ``capture.up`` given, 12 turns about that axis) and refining each by a trimmed, symmetric ICP with scale;
the matching whose ICP ends closest wins. Garments hang from the top (a skirt or trousers from the waist, a shirt or
dress from the shoulders), so with the default ``anchor=top`` the scale and position are then refined on the top
band only: a skirt longer than the template keeps its length and still sits at the waist.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import permutations, product

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from pipeline.errors import InvalidInput
from pipeline.guidance.capture.io import CAPTURE_FIELD

ICP_POINTS = 3000
"""Points of each side the final ICP matches (subsampled: its accuracy is far below a garment's detail at this)."""
SEARCH_POINTS = 800
"""... and the orientation search, which only has to tell the right matching from 23 wrong ones."""
BAND_POINTS = 40000
"""Capture points the top band's envelope is measured on (all the template's samples are used)."""
SEARCH_ITERATIONS = 15
REFINE_ITERATIONS = 40
TRIM_QUANTILE = 0.9
"""Share of nearest-neighbour pairs kept each ICP step: the worst tenth is leftover floaters or detail the template
lacks, which would otherwise pull the fit."""


@dataclass(frozen=True)
class Similarity:
    """``x -> scale * rotation @ x + translation`` (capture units -> metres on the body)."""

    scale: float
    rotation: np.ndarray
    translation: np.ndarray

    def apply(self, points: np.ndarray) -> np.ndarray:
        return self.scale * np.asarray(points, float) @ self.rotation.T + self.translation


@dataclass(frozen=True)
class AlignSettings:
    """The alignment's overrides (the ``capture.up``, ``capture.scale``, ``capture.offset_m``, ``capture.anchor``
    job options)."""

    up: np.ndarray | None = None
    """The capture's up direction in its own frame (unit), or None to estimate it."""
    scale: float | None = None
    """Metres per capture unit, or None to estimate it from the template."""
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """Added to the aligned capture's position (metres, body frame)."""
    anchor: str = "top"
    """``top``: scale and position from the top band (where the garment hangs from); ``whole``: from everything."""
    band_share: float = 0.15
    """The top band is this share of the template's height."""
    max_fit_share: float = 0.08
    """A capture whose aligned mean distance to the template exceeds this share of the template's height is not
    the prompt's kind of garment."""


@dataclass(frozen=True)
class Alignment:
    similarity: Similarity
    fit_m: float
    """Trimmed symmetric mean distance to the template after the fit (metres)."""
    candidates: int
    up_in_capture: np.ndarray
    """The capture-frame direction that became +Y."""

    def as_dict(self) -> dict[str, object]:
        rot = Rotation.from_matrix(self.similarity.rotation)
        return {"scale": round(self.similarity.scale, 6),
                "rotation_xyz_deg": [round(float(a), 3) for a in rot.as_euler("xyz", degrees=True)],
                "translation_m": [round(float(a), 5) for a in self.similarity.translation],
                "up_in_capture": [round(float(a), 4) for a in self.up_in_capture],
                "fit_mm": round(1000 * self.fit_m, 2), "candidates": self.candidates}


def _umeyama(src: np.ndarray, dst: np.ndarray, with_scale: bool) -> tuple[float, np.ndarray, np.ndarray]:
    """Least-squares similarity src -> dst (Umeyama 1991): scale, rotation (proper), translation."""
    mu_s, mu_d = src.mean(0), dst.mean(0)
    a, b = src - mu_s, dst - mu_d
    u, sig, vt = np.linalg.svd(b.T @ a / len(src))
    d = np.ones(3)
    if np.linalg.det(u) * np.linalg.det(vt) < 0:
        d[2] = -1.0
    rot = u @ np.diag(d) @ vt
    var = (a ** 2).sum() / len(src)
    scale = float((sig * d).sum() / var) if with_scale else 1.0
    return scale, rot, mu_d - scale * rot @ mu_s


def _pairs(moved: np.ndarray, dst: np.ndarray, dst_tree: cKDTree):
    """Trimmed symmetric nearest-neighbour pairs: (capture ids, template ids, their cost)."""
    d1, j1 = dst_tree.query(moved)
    d2, j2 = cKDTree(moved).query(dst)
    k1, k2 = d1 <= np.quantile(d1, TRIM_QUANTILE), d2 <= np.quantile(d2, TRIM_QUANTILE)
    src_ids = np.concatenate([np.flatnonzero(k1), j2[k2]])
    dst_ids = np.concatenate([j1[k1], np.flatnonzero(k2)])
    return src_ids, dst_ids, 0.5 * (float(d1[k1].mean()) + float(d2[k2].mean()))


def icp(src: np.ndarray, dst: np.ndarray, start: Similarity, iterations: int, with_scale: bool,
        dst_tree: cKDTree | None = None) -> tuple[Similarity, float]:
    """Refine ``start`` so that ``src`` lies on ``dst`` (both ``[N, 3]``); returns the fit and its trimmed cost."""
    tree = dst_tree if dst_tree is not None else cKDTree(dst)
    sim, best, best_cost = start, start, np.inf
    for _ in range(iterations):
        src_ids, dst_ids, cost = _pairs(sim.apply(src), dst, tree)
        if cost > best_cost * (1 - 1e-4):
            break  # converged (or, with trimming, started to wander): keep the best fit reached
        best, best_cost = sim, cost
        if with_scale:
            scale, rot, trans = _umeyama(src[src_ids], dst[dst_ids], True)
        else:  # the scale is the user's: fit rotation and translation to the scaled points
            scale = sim.scale
            _, rot, trans = _umeyama(scale * src[src_ids], dst[dst_ids], False)
        sim = Similarity(scale, rot, trans)
    else:
        cost = _pairs(sim.apply(src), dst, tree)[2]
        if cost < best_cost:
            best, best_cost = sim, cost
    return best, best_cost


def _principal_axes(points: np.ndarray) -> np.ndarray:
    _, _, vt = np.linalg.svd(points - points.mean(0), full_matrices=False)
    return vt.T  # columns: widest first


def _rotation_to(direction: np.ndarray, target: np.ndarray) -> np.ndarray:
    a, b = direction / np.linalg.norm(direction), target / np.linalg.norm(target)
    rot, _ = Rotation.align_vectors(b[None], a[None])
    return rot.as_matrix()


def candidate_rotations(src: np.ndarray, dst: np.ndarray, up: np.ndarray | None) -> list[np.ndarray]:
    """Starting rotations capture -> template: principal-frame matchings, or turns about a given up axis."""
    if up is not None:
        tilt = _rotation_to(up, np.array([0.0, 1.0, 0.0]))
        return [Rotation.from_euler("y", k * 30.0, degrees=True).as_matrix() @ tilt for k in range(12)]
    e_src, e_dst = _principal_axes(src), _principal_axes(dst)
    rotations = []
    for perm in permutations(range(3)):
        for signs in product((1.0, -1.0), repeat=3):
            rot = e_dst @ (np.eye(3)[:, list(perm)] * np.asarray(signs)) @ e_src.T
            if np.linalg.det(rot) > 0:
                rotations.append(rot)
    return rotations


def _band(points: np.ndarray, height_m: float) -> np.ndarray:
    top = np.percentile(points[:, 1], 99.5)
    return np.flatnonzero(points[:, 1] >= top - height_m)


def _band_anchor(points: np.ndarray, bins: int = 36) -> tuple[np.ndarray, np.ndarray]:
    """The band's anchor (x, z of its middle, y of its top) and its outer radius about it at each azimuth bin.

    The outer envelope, not a point-to-point fit: a template's top band has inner layers (a waistband's facing, a
    collar's stand) that a capture sees only from outside, and nearest-point pairs with them pull the fit inwards.
    """
    lo, hi = np.percentile(points[:, [0, 2]], [1, 99], axis=0)
    middle = 0.5 * (lo + hi)
    anchor = np.array([middle[0], np.percentile(points[:, 1], 99.5), middle[1]])
    dx, dz = points[:, 0] - middle[0], points[:, 2] - middle[1]
    which = ((np.arctan2(dx, dz) + np.pi) / (2 * np.pi) * bins).astype(int) % bins
    radius = np.hypot(dx, dz)
    profile = np.array([np.percentile(radius[which == b], 90) if (which == b).sum() >= 3 else np.nan
                        for b in range(bins)])
    return anchor, profile


def _refine_on_band(src: np.ndarray, dst: np.ndarray, sim: Similarity, band_m: float, with_scale: bool,
                    iterations: int = 8) -> Similarity:
    """Scale and translation (the rotation kept) that put the capture's top band on the template's: its top at
    the template's top, its middle on the template's, its outer radius (median over azimuths) the template's."""
    target, target_profile = _band_anchor(dst[_band(dst, band_m)])
    for _ in range(iterations):
        moved = sim.apply(src)
        anchor, profile = _band_anchor(moved[_band(moved, band_m)])
        ratios = target_profile / profile
        ratio = float(np.nanmedian(ratios)) if with_scale and np.isfinite(ratios).any() else 1.0
        sim = Similarity(sim.scale * ratio, sim.rotation, ratio * (sim.translation - anchor) + target)
    return sim


def align_capture(capture_points: np.ndarray, template_points: np.ndarray, settings: AlignSettings,
                  seed: int = 0) -> Alignment:
    """The similarity putting ``capture_points`` (the cropped garment) where ``template_points`` (samples of the
    template surface, metres, on the body) are; a capture that fits no orientation well is refused."""
    rng = np.random.default_rng(seed)
    src = np.asarray(capture_points[rng.choice(len(capture_points), min(ICP_POINTS, len(capture_points)),
                                               replace=False)], float)
    dst = np.asarray(template_points[rng.choice(len(template_points), min(ICP_POINTS, len(template_points)),
                                                replace=False)], float)
    tree = cKDTree(dst)
    src_few, dst_few = src[:SEARCH_POINTS], dst[:SEARCH_POINTS]  # already in random order
    tree_few = cKDTree(dst_few)
    with_scale = settings.scale is None
    rms_src = float(np.sqrt(((src - src.mean(0)) ** 2).sum(1).mean()))
    rms_dst = float(np.sqrt(((dst - dst.mean(0)) ** 2).sum(1).mean()))
    scale0 = rms_dst / max(rms_src, 1e-12) if with_scale else float(settings.scale)
    best: tuple[float, Similarity] | None = None
    rotations = candidate_rotations(src, dst, settings.up)
    for rot in rotations:
        start = Similarity(scale0, rot, dst.mean(0) - scale0 * rot @ src.mean(0))
        sim, cost = icp(src_few, dst_few, start, SEARCH_ITERATIONS, with_scale, tree_few)
        if np.isfinite(cost) and (best is None or cost < best[0]):
            best = (cost, sim)
    assert best is not None
    sim, cost = icp(src, dst, best[1], REFINE_ITERATIONS, with_scale, tree)
    height = float(np.ptp(dst[:, 1]))
    if settings.anchor == "top":
        band_m = settings.band_share * height
        # The band's envelope from many points: its radius per azimuth bin is a percentile, noisy on a few.
        many_src = np.asarray(capture_points[rng.choice(len(capture_points), min(BAND_POINTS, len(capture_points)),
                                                        replace=False)], float)
        many_dst = np.asarray(template_points, float)
        sim = _refine_on_band(many_src, many_dst, sim, band_m, with_scale)
        # A garment longer than the template tips the whole-shape fit: once it hangs from the right place, the
        # rotation is fitted again on the part of it within the template's height only.
        bottom = np.percentile(dst[:, 1], 0.5)
        for _ in range(2):
            ids = np.flatnonzero(sim.apply(src)[:, 1] >= bottom)
            sim, _ = icp(src[ids], dst, sim, REFINE_ITERATIONS // 2, False, tree)
            sim = _refine_on_band(many_src, many_dst, sim, band_m, with_scale)
        cost = _pairs(sim.apply(src), dst, tree)[2]
    sim = Similarity(sim.scale, sim.rotation, sim.translation + np.asarray(settings.offset_m, float))
    limit_m = settings.max_fit_share * height
    if not np.isfinite(sim.scale) or sim.scale <= 0 or cost > limit_m:
        raise InvalidInput(
            f"{CAPTURE_FIELD}: the captured object does not fit the prompt's garment in any orientation (mean "
            f"distance {1000 * cost:.0f} mm after alignment, expected under {1000 * limit_m:.0f} mm); check the "
            "prompt's garment kind, or give capture.up / capture.scale", field=CAPTURE_FIELD)
    return Alignment(sim, cost, len(rotations), sim.rotation.T @ np.array([0.0, 1.0, 0.0]))
