"""``python -m bench.teacher_views JOB_FOLDER``: what a job's views.npz disagrees with the embedded teacher on.

The deformer fits views.npz (the Gaussians' renders in the real chain). Here each of its 24 views is compared with
the teacher's own render of the same camera (``EmbeddedGuidance.render_targets``, the truth the views stand for,
which the fit never sees), and so are the job's meshes (template, coarse, fine where present) rendered the same
way, so one reads off whether a target is nearer the teacher than the mesh the deformer starts from:

- ``mask_iou``: the views' mask (alpha >= its threshold) against the teacher's coverage >= 0.5;
- ``normal_deg``: mean angle between the views' normals and the teacher's on pixels both cover fully;
- ``depth_mm``: median and mean |camera depth - teacher depth| on the same pixels (the views' ``depth``);
- the same three for each mesh (its rasterised coverage, interpolated normals and depth).

Prints one line per view and a summary per source; the last line is one JSON object.
"""

from __future__ import annotations

import pipeline.render  # noqa: F401  (sets passive OpenMP waiting before torch loads)

import argparse
import json
from pathlib import Path

import numpy as np
import torch

INTERIOR_ALPHA = 0.99
"""Pixels the teacher covers at least this much: silhouette pixels average garment and background and their
normals and depths are not one surface's."""


def teacher_guide(folder: Path, seed: int, preset: str):
    """The job's embedded guide, rebuilt from its spec and template (deterministic in them)."""
    from pipeline.guidance.registry import guidance_from_job
    from pipeline.presets import get_preset
    from pipeline.splats.stage import load_scene

    return guidance_from_job({}, load_scene(folder, seed), get_preset(preset))


def _angle_deg(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    cos = (a * b).sum(-1) / (a.norm(dim=-1) * b.norm(dim=-1)).clamp_min(1e-9)
    return torch.rad2deg(torch.arccos(cos.clamp(-1, 1)))


def compare(mask: torch.Tensor, normals: torch.Tensor, depth: torch.Tensor | None, teacher) -> list[dict]:
    """Per view: mask IoU, normal angle (deg) and depth error (mm) of ``[B, H, W]`` mask, ``[B, H, W, 3]``
    normals and ``[B, H, W]`` depth against the teacher's ``TargetViews``."""
    t_mask = teacher.alpha >= 0.5
    interior = teacher.alpha >= INTERIOR_ALPHA
    rows = []
    for i in range(len(mask)):
        mine, theirs = mask[i], t_mask[i]
        union = int((mine | theirs).sum())
        row = {"mask_iou": round(int((mine & theirs).sum()) / max(union, 1), 4)}
        both = mine & interior[i] & (normals[i].norm(dim=-1) > 0.5)
        if both.any():
            row["normal_deg"] = round(float(_angle_deg(normals[i][both], teacher.normals[i][both]).mean()), 2)
        if depth is not None:
            seen = both & (depth[i] > 0)
            if seen.any():
                err = (depth[i][seen] - teacher.depth[i][seen]).abs() * 1e3
                row["depth_mm_median"] = round(float(err.median()), 3)
                row["depth_mm_mean"] = round(float(err.mean()), 3)
                # signed: positive = farther from the camera than the teacher (inside the garment's relief)
                row["depth_mm_signed_median"] = round(float(((depth[i][seen] - teacher.depth[i][seen]) * 1e3)
                                                            .median()), 3)
        rows.append(row)
    return rows


def mesh_views(verts_m: np.ndarray, faces: np.ndarray, cameras) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """Coverage (bool), camera-facing unit normals and camera depth of a mesh in ``cameras``."""
    from pipeline.deform.render_ops import render_geometry

    render = render_geometry(torch.as_tensor(verts_m, dtype=torch.float32),
                             torch.as_tensor(faces, dtype=torch.int64), cameras, True)
    b, h, w = render.raster.shape
    normals = render.normals
    normals = torch.where(((normals * render.view_dirs).sum(-1) > 0)[:, None], -normals, normals)
    image = torch.zeros(b * h * w, 3)
    image[render.fg_index] = normals
    return render.raster.coverage > 0.5, image.reshape(b, h, w, 3), render.raster.depth


def summary(rows: list[dict]) -> dict:
    keys = sorted({k for r in rows for k in r})
    return {k: round(float(np.mean([r[k] for r in rows if k in r])), 3) for k in keys}


@torch.no_grad()
def measure(folder: Path, seed: int = 0, preset: str = "draft") -> dict:
    """Per-view and mean figures of the views and of every mesh in ``folder`` against the teacher."""
    from pipeline.deform.guidance import read_views
    from pipeline.template.io import read_template_ply

    views = read_views(folder / "views.npz")
    with np.load(folder / "views.npz") as data:
        threshold = float(data["mask_threshold"]) if "mask_threshold" in data.files else 0.5
        alpha = torch.from_numpy(data["alpha"]) if "alpha" in data.files else views.mask
    guide = teacher_guide(folder, seed, preset)
    teacher = guide.render_targets(views.cameras)
    sources = {"views": compare(alpha >= threshold, views.normals, views.depth, teacher)}
    for name in ("template", "coarse", "fine"):
        path = folder / f"{name}.ply"
        if path.is_file():
            v, f = read_template_ply(path)
            sources[name] = compare(*mesh_views(v, f, views.cameras), teacher)
    return {"folder": str(folder), "per_view": sources, "mean": {k: summary(r) for k, r in sources.items()}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--preset", default="draft")
    args = parser.parse_args()
    figures = measure(args.folder, args.seed, args.preset)
    names = list(figures["per_view"])
    print("view " + " ".join(f"{n + ' IoU/deg/mm':>24}" for n in names))
    for i in range(len(figures["per_view"]["views"])):
        cells = []
        for n in names:
            r = figures["per_view"][n][i]
            cells.append(f"{r['mask_iou']:6.3f} {r.get('normal_deg', float('nan')):6.2f} "
                         f"{r.get('depth_mm_median', float('nan')):6.2f}")
        print(f"{i:>4} " + " ".join(f"{c:>24}" for c in cells))
    for n, m in figures["mean"].items():
        print(n, m)
    print(json.dumps(figures["mean"]))


if __name__ == "__main__":
    main()
