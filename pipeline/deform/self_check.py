""""No stage makes it worse": the deformer's output against its input, on guidance views it did not fit.

Every ``HELD_OUT_EVERY``-th guidance view is kept out of both optimisation stages. On those cameras the template and
the fine mesh are each rendered and compared with the views the stage judges by (``stage.judging_views``: the
guidance's own renders of those cameras where it can make them, else the Gaussians'): mask IoU (the mesh's coverage
sampled as the views' mask was made, 2x2 a pixel against a soft alpha, at pixel centres against a binary mask:
``coverage_iou``) and the mean angle between the
mesh's and the guidance's normals where both cover the pixel.
One figure orders them: ``error = normal_error_deg + 90 * (1 - mask_iou)`` (a pixel only one of them covers counts
about as much as a normal at right angles). Where the views carry depth (the Gaussians' or the guide's), the mean
depth difference on pixels both cover (``depth_error_mm``) is the geometry itself: a mesh that moved a few
millimetres off the garment keeps its silhouette and normals within a pixel's worth, and only depth shows it. An
output replaces its input only when its error is lower, neither its normal error nor its depth error is higher
and it does not cross itself or the body where its input did not (``improves``).
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from pipeline.deform.guidance import Guidance
from pipeline.deform.render_ops import render_geometry
from pipeline.render.cameras import Cameras
from pipeline.render.mesh_raster import rasterize

HELD_OUT_EVERY = 6
"""One guidance view in this many is held out of the fit (4 of the paper's 24)."""
MISMATCH_DEG = 90.0
"""What a pixel covered by only one of mesh and guidance costs in the combined error."""


def split_views(count: int, every: int = HELD_OUT_EVERY) -> tuple[torch.Tensor, torch.Tensor]:
    """Indices ``(train, held_out)`` of ``count`` views: every ``every``-th view (from the 3rd) is held out; with
    fewer than ``2 * every`` views nothing is held out (the fit needs them all)."""
    index = torch.arange(count)
    if count < 2 * every:
        return index, index[:0]
    held = (index % every) == (every // 2)
    return index[~held], index[held]


COVERAGE_SAMPLES_PER_SIDE = 2
"""Against a soft alpha, a mesh's coverage of a pixel, for the mask IoU, is the share of this many by this many
samples it covers: as the embedded guide measures its teacher's alpha (``EmbeddedOptions.supersample``), and an area
coverage as a Gaussian's alpha is."""


def coverage_samples_per_side(mask: torch.Tensor) -> int:
    """How finely to sample a mesh's coverage to compare it with ``mask`` as that mask was made: a binary mask
    (views.npz's thresholded opacity, a rasterised known garment) is one sample a pixel, so the mesh is sampled at
    pixel centres (the known garment's own surface then scores 1, as at 2x2 against the teacher's alpha)."""
    binary = bool(((mask == 0) | (mask == 1)).all())
    return 1 if binary else COVERAGE_SAMPLES_PER_SIDE


def sampled_coverage(verts_m: torch.Tensor, faces: torch.Tensor, cameras: Cameras,
                     per_side: int = COVERAGE_SAMPLES_PER_SIDE) -> torch.Tensor:
    """``[B, H, W]`` share of each pixel's ``per_side``-squared sample points that the mesh covers."""
    hard = rasterize(verts_m, faces, cameras=cameras.scaled(per_side)).coverage
    return F.avg_pool2d(hard[:, None], per_side)[:, 0]


def coverage_iou(mine: torch.Tensor, theirs: torch.Tensor) -> float:
    """Soft IoU of two coverages in [0, 1]: sum of the pixelwise minimum over sum of the maximum (1 for equal ones).

    Not each thresholded at 0.5: the mesh's antialiased mask against the teacher's sampled alpha put the teacher's
    own surface at IoU 0.969 on the sewn cargo trousers' held-out views (the half-covered pixels, alpha exactly
    0.5 at 2x2 samples, fell out of one mask and into the other), and a deformed mesh nearer the teacher in Chamfer
    and normals lost to its template on mask IoU alone."""
    union = torch.maximum(mine, theirs).sum().item()
    return torch.minimum(mine, theirs).sum().item() / union if union else 1.0


@torch.no_grad()
def view_agreement(verts_m: np.ndarray, faces: np.ndarray, views: Guidance) -> dict[str, float]:
    """Mask IoU, mean normal error (deg) and the combined error of a mesh on ``views``."""
    v = torch.as_tensor(np.asarray(verts_m), dtype=torch.float32)
    f = torch.as_tensor(np.asarray(faces), dtype=torch.int64)
    render = render_geometry(v, f, views.cameras, True)
    mine = render.mask > 0.5
    theirs = views.mask > 0.5
    samples = coverage_samples_per_side(views.mask)
    # one sample a pixel is the raster the normals came from: not rasterised a second time
    coverage = render.raster.coverage if samples == 1 else sampled_coverage(v, f, views.cameras, samples)
    iou = coverage_iou(coverage, views.mask.float())
    target = views.normals.reshape(-1, 3)[render.fg_index]
    both = theirs.reshape(-1)[render.fg_index] & (target.norm(dim=-1) > 0.5)
    cos = (render.normals[both] * target[both]).sum(-1).abs() / target[both].norm(dim=-1).clamp_min(1e-6)
    normal_deg = float(torch.rad2deg(torch.arccos(cos.clamp(0, 1))).mean()) if both.any() else MISMATCH_DEG
    figures = {"mask_iou": round(float(iou), 4), "normal_error_deg": round(normal_deg, 3),
               "error": round(normal_deg + MISMATCH_DEG * (1.0 - float(iou)), 3)}
    if views.depth is not None:
        mesh_depth = render.raster.depth
        seen = mine & theirs & (views.depth > 0) & (mesh_depth > 0)
        if seen.any():
            figures["depth_error_mm"] = round(float((mesh_depth[seen] - views.depth[seen]).abs().mean()) * 1e3, 3)
    return figures


NORMAL_SLACK_OF_MASK_GAIN = 0.1
"""The normal error may rise by at most this share of what the silhouette gained (in the combined error's degrees)."""


def improves(output: dict[str, float], start: dict[str, float]) -> bool:
    """Whether ``output``'s held-out figures beat ``start``'s: a lower error, a normal error no higher than a tenth of
    the silhouette's gain allows and, where both have one, a depth error no higher.

    The normal error on its own: in the combined error a silhouette that follows the envelope of pleats and folds
    buys its normals' loss back in mask IoU. On the real chain's pleated skirt (seed 1) the coarse mesh did just that
    (IoU 0.981 -> 0.990, normals 10.0 -> 10.7 deg, combined 11.74 -> 11.59) while it moved 9% farther from the
    teacher (1.80 -> 1.96 mm) and its normals 3 deg further off: its silhouette bought 0.8 deg, a tenth of it allows
    0.08 deg. A garment whose shape really changes gains far more: a capture 12 cm longer than its template
    (IoU 0.68 -> 0.77, 8.2 deg, a tenth 0.8) with normals 11.53 -> 11.88 deg is handed on.

    Where the figures carry ``crosses`` (the mesh, cleared of the body, still passes through the body or itself:
    ``cloth_crosses``), an output that crosses never beats a start that does not, whatever its views say: the real
    chain's cargo trousers (seed 0) came out of the coarse stage 40% nearer the teacher with 28 face pairs of a
    pocket and its leg through each other, which no cloth engine can simulate."""
    if output.get("crosses", False) and not start.get("crosses", False):
        return False
    mask_gain_deg = MISMATCH_DEG * max(0.0, output["mask_iou"] - start["mask_iou"])
    normal_rise_deg = output["normal_error_deg"] - start["normal_error_deg"]
    if output["error"] >= start["error"] or normal_rise_deg > NORMAL_SLACK_OF_MASK_GAIN * mask_gain_deg:
        return False
    return not ("depth_error_mm" in output and "depth_error_mm" in start
                and output["depth_error_mm"] > start["depth_error_mm"])
