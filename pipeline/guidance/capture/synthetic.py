"""Known garments and synthetic captures of them: the truth the capture route is scored against.

A known garment here is not a template: a knife-pleated skirt whose waist sits where
the body's waist is (the template's waist loop says where), longer than the template and flaring past its hem, with
sharp pleat folds that deepen towards the hem; a top cut looser than the template, hanging from the template's
shoulders in folds, on a finer mesh. Its capture is what a splat trainer would export for it: flat
Gaussians on the surface (SH degree 3, noisy positions), floaters around it, a floor under it, all moved into a
trainer's frame (another up axis, another unit, another origin).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
import trimesh
from scipy.spatial.transform import Rotation

from pipeline.render.gaussian_project import SH_C0
from pipeline.render.splat_ply import SplatCloud
from pipeline.splats.gaussians import rotmat_to_quat
from pipeline.geometry.normals import tangent_frame


@dataclass(frozen=True)
class KnownGarment:
    """A garment mesh in the body's frame (metres, Y up) and its openings (label -> boundary loop vertex ids)."""

    vertices_m: np.ndarray
    faces: np.ndarray
    openings: dict[str, np.ndarray]


def _ring_radii(vertices: np.ndarray, centre: np.ndarray, ys: np.ndarray, theta: np.ndarray, band_m: float,
                bins: int = 36) -> np.ndarray:
    """Radius ``[len(ys), len(theta)]`` of the template's outer surface about the vertical axis through ``centre``,
    at each height and azimuth (the body the garment was cut for: a real skirt fits the same body)."""
    azimuth = np.arctan2(vertices[:, 0] - centre[0], vertices[:, 2] - centre[2]) % (2 * np.pi)
    radius = np.hypot(vertices[:, 0] - centre[0], vertices[:, 2] - centre[2])
    edges = np.arange(bins) * 2 * np.pi / bins + np.pi / bins
    out = np.empty((len(ys), len(theta)))
    for i, y in enumerate(ys):
        near = np.abs(vertices[:, 1] - y) <= band_m
        which = (azimuth[near] / (2 * np.pi) * bins).astype(int) % bins
        per_bin = np.full(bins, np.nan)
        for b in range(bins):
            values = radius[near][which == b]
            if len(values):
                per_bin[b] = np.median(values)  # the band spans rows above and below: their middle
        if np.isnan(per_bin).all():
            out[i] = out[i - 1] if i else 0.15
            continue
        good = ~np.isnan(per_bin)
        filled = np.interp(edges, edges[good], per_bin[good], period=2 * np.pi)
        smooth = np.convolve(np.concatenate([filled[-2:], filled, filled[:2]]), np.ones(5) / 5, mode="valid")
        out[i] = np.interp(theta, edges, smooth, period=2 * np.pi)
    return out


def pleated_skirt(template_vertices: np.ndarray, waist_loop: np.ndarray, hem_loop: np.ndarray, *,
                  extra_length_m: float = 0.06, flare_m: float = 0.04, pleats: int = 16,
                  pleat_depth_m: float = 0.014, rows: int = 90, segments: int = 288) -> KnownGarment:
    """A knife-pleated skirt hanging from the template's waist, ``extra_length_m`` longer than the template."""
    verts = np.asarray(template_vertices, float)
    waist, hem = verts[waist_loop], verts[hem_loop]
    centre = waist.mean(0)
    top_y, template_hem_y = float(waist[:, 1].mean()), float(hem[:, 1].mean())
    bottom_y = template_hem_y - extra_length_m
    ys = np.linspace(top_y, bottom_y, rows)
    band = 0.6 * (top_y - template_hem_y) / rows + 0.01
    theta = np.arange(segments) * 2 * np.pi / segments
    inside = ys >= template_hem_y
    radii = np.empty((rows, segments))
    radii[inside] = _ring_radii(verts, centre, ys[inside], theta, band)
    past = (template_hem_y - ys[~inside]) / max(extra_length_m, 1e-9)
    radii[~inside] = radii[inside][-1][None] + flare_m * past[:, None]  # flaring on past the template's hem
    down = (top_y - ys) / (top_y - bottom_y)
    saw = (pleats * theta / (2 * np.pi)) % 1.0  # knife pleats: a slow rise, then a sharp fold back
    depth = pleat_depth_m * np.clip(down, 0, 1) ** 0.7
    radial = radii + depth[:, None] * (saw[None, :] - 0.5)
    x = radial * np.sin(theta)[None, :]
    z = radial * np.cos(theta)[None, :]
    vertices = np.stack([x + centre[0], np.repeat(ys[:, None], segments, 1), z + centre[2]], -1).reshape(-1, 3)
    faces = []
    for i in range(rows - 1):
        a = i * segments + np.arange(segments)
        b = i * segments + (np.arange(segments) + 1) % segments
        faces += [np.stack([a, a + segments, b], 1), np.stack([b, a + segments, b + segments], 1)]
    openings = {"waist": np.arange(segments), "hem": (rows - 1) * segments + np.arange(segments)}
    return KnownGarment(vertices, np.concatenate(faces).astype(np.int64), openings)


def loose_top(template_vertices: np.ndarray, template_faces: np.ndarray, openings: dict[str, np.ndarray], *,
              ease_m: float = 0.018, folds: int = 7, fold_depth_m: float = 0.008,
              subdivisions: int = 1) -> KnownGarment:
    """A top cut looser than the template and hanging in folds: the template's surface moved out along its normals
    by ``ease_m`` below the shoulders (the shoulder seams rest where the template's do, as a real top hangs from
    them), plus vertical folds deepening towards the hem, on a finer mesh than the template's. The openings keep
    their labels (neck, arms, hem) and loops."""
    from pipeline.geometry.normals import vertex_normals

    verts = np.asarray(template_vertices, float)
    faces = np.asarray(template_faces, np.int64)
    mesh = trimesh.Trimesh(verts, faces, process=False)
    for _ in range(subdivisions):  # new vertices go after the old ones: the opening loops' ids stay valid
        v, f = trimesh.remesh.subdivide(mesh.vertices, mesh.faces)
        mesh = trimesh.Trimesh(v, f, process=False)
    vertices = np.asarray(mesh.vertices, float)
    normals = vertex_normals(vertices, np.asarray(mesh.faces))
    top_y, bottom_y = float(vertices[:, 1].max()), float(vertices[:, 1].min())
    down = np.clip((top_y - vertices[:, 1]) / max(top_y - bottom_y, 1e-9), 0.0, 1.0)
    hang = np.clip(down / 0.12, 0.0, 1.0)  # nothing moves at the shoulder line; full ease a few cm below it
    centre = vertices.mean(0)
    theta = np.arctan2(vertices[:, 0] - centre[0], vertices[:, 2] - centre[2])
    fold = fold_depth_m * down ** 1.5 * np.sin(folds * theta)
    moved = vertices + normals * (ease_m * hang + fold)[:, None]
    return KnownGarment(moved, np.asarray(mesh.faces, np.int64), {k: np.asarray(v) for k, v in openings.items()})


@dataclass(frozen=True)
class CaptureRecipe:
    """How a synthetic capture is made from a known garment."""

    gaussians: int = 20000
    position_noise_m: float = 0.0015
    floater_share: float = 0.03
    floor_share: float = 0.25
    sh_degree: int = 3
    units_per_m: float = 2.7
    """The trainer's unit: 2.7 capture units to the metre."""
    seed: int = 0


def _trainer_frame(seed: int, units_per_m: float) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed + 101)
    rotation = Rotation.random(random_state=seed + 7).as_matrix()
    return rotation, rng.uniform(-3, 3, 3)


def synthetic_capture(garment: KnownGarment, recipe: CaptureRecipe = CaptureRecipe(),
                      colour=(0.72, 0.12, 0.15)) -> tuple[SplatCloud, dict[str, object]]:
    """A capture of ``garment``: surface Gaussians plus floaters and a floor, in a random trainer frame.

    Returns the cloud and what was done (the frame's rotation, unit and offset, and the counts of each part).
    """
    rng = np.random.default_rng(recipe.seed)
    mesh = trimesh.Trimesh(garment.vertices_m, garment.faces, process=False)
    points, face_ids = trimesh.sample.sample_surface(mesh, recipe.gaussians, seed=recipe.seed)
    normals = np.asarray(mesh.face_normals[face_ids])
    spacing = float(np.sqrt(mesh.area / recipe.gaussians))
    points = points + rng.normal(0, recipe.position_noise_m, points.shape)
    t1, t2 = tangent_frame(normals)
    surface_quats = rotmat_to_quat(np.stack([t1, t2, normals], axis=2))
    surface_scales = np.tile([0.7 * spacing, 0.7 * spacing, 0.08 * spacing], (len(points), 1))
    shade = 0.85 + 0.15 * np.sin(points[:, 1] * 40.0)[:, None]
    surface_rgb = np.clip(np.asarray(colour)[None] * shade + rng.normal(0, 0.02, points.shape), 0, 1)
    surface_opacity = rng.uniform(0.8, 0.99, len(points))

    lo, hi = garment.vertices_m.min(0), garment.vertices_m.max(0)
    size = hi - lo
    n_float = int(recipe.floater_share * recipe.gaussians)
    floaters = rng.uniform(lo - size, hi + size, (n_float, 3))
    n_floor = int(recipe.floor_share * recipe.gaussians)
    floor = np.stack([rng.uniform(-1.0, 1.0, n_floor), np.full(n_floor, lo[1] - 0.25),
                      rng.uniform(-1.0, 1.0, n_floor)], 1) + np.array([lo[0] + hi[0], 0, lo[2] + hi[2]]) / 2
    floor_spacing = float(np.sqrt(4.0 / max(n_floor, 1)))

    means = np.concatenate([points, floaters, floor])
    floater_quats = Rotation.random(n_float, random_state=recipe.seed).as_quat()[:, [3, 0, 1, 2]]
    quats = np.concatenate([surface_quats, floater_quats, np.tile([[np.sqrt(0.5), np.sqrt(0.5), 0, 0]], (n_floor, 1))])
    scales = np.concatenate([surface_scales, rng.uniform(0.2, 3.0, (n_float, 3)) * spacing,
                             np.tile([0.7 * floor_spacing, 0.7 * floor_spacing, 0.05 * floor_spacing], (n_floor, 1))])
    opacities = np.concatenate([surface_opacity, rng.uniform(0.02, 0.9, n_float), np.full(n_floor, 0.95)])
    rgb = np.concatenate([surface_rgb, rng.uniform(0, 1, (n_float, 3)), np.full((n_floor, 3), 0.55)])
    n_coeffs = (recipe.sh_degree + 1) ** 2
    sh = np.zeros((len(means), n_coeffs, 3))
    sh[:, 0] = (rgb - 0.5) / SH_C0
    sh[:, 1:] = rng.normal(0, 0.03, (len(means), n_coeffs - 1, 3))  # a little view dependence, as trainers leave

    rotation, offset = _trainer_frame(recipe.seed, recipe.units_per_m)
    moved = recipe.units_per_m * means @ rotation.T + offset
    turned = (Rotation.from_matrix(rotation) * Rotation.from_quat(quats[:, [1, 2, 3, 0]])).as_quat()[:, [3, 0, 1, 2]]
    cloud = SplatCloud(
        means=torch.tensor(moved, dtype=torch.float32), quats=torch.tensor(turned, dtype=torch.float32),
        scales=torch.tensor(scales * recipe.units_per_m, dtype=torch.float32),
        opacities=torch.tensor(opacities, dtype=torch.float32), sh=torch.tensor(sh, dtype=torch.float32))
    info = {"rotation": rotation, "units_per_m": recipe.units_per_m, "offset": offset,
            "surface": len(points), "floaters": n_float, "floor": n_floor}
    return cloud, info
