"""The Gaussian stage end to end on the embedded guide: files, views, masks, normals, held-out agreement."""

from __future__ import annotations

import json

import numpy as np
import torch
from skimage.color import deltaE_ciede2000, rgb2lab

from pipeline.render.splat_ply import read_splat_ply


def test_stage_writes_its_files_and_announces_previews(splats_run):
    folder, result, events = splats_run
    for name in ("gaussians.ply", "gaussians.spz", "views.npz", "splats_preview.png", "splats_normals.png",
                 "metrics.json"):
        assert name in result.files and (folder / name).stat().st_size > 0
    previews = {e["artifact"] for e in events if e["type"] == "preview"}
    assert previews == {"splats_preview.png", "splats_normals.png"}
    fractions = [e["progress"] for e in events if e["type"] == "progress"]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0


def test_heldout_views_match_the_guide(splats_run):
    metrics = json.loads((splats_run[0] / "metrics.json").read_text())["splats"]
    assert metrics["heldout_psnr_db"] >= 28.0, metrics
    assert metrics["mask_iou"] >= 0.97, metrics
    assert metrics["gaussians_final"] != metrics["gaussians_initial"]  # density control ran
    assert metrics["guidance"]["kind"] == "embedded"
    # The reference views are the teacher's; the fit beat the Gaussians it started as (on the template) on them.
    assert metrics["guidance"]["teacher_faces"] >= 4 * 4000
    check = metrics["self_check"]
    assert metrics["kept_input"] is False
    assert check["fitted"]["heldout_psnr_db"] > check["initial"]["heldout_psnr_db"], check


def test_views_npz_holds_24_cameras_images_masks_and_normals(splats_run):
    views = np.load(splats_run[0] / "views.npz")
    h, w = views["image_size"]
    assert views["rgb"].shape == (24, h, w, 3) and views["rgb"].dtype == np.uint8
    assert views["world_to_cam"].shape == (24, 4, 4) and views["intrinsics"].shape == (24, 3, 3)
    mask, alpha = views["mask"], views["alpha"].astype(np.float32)
    assert np.array_equal(mask, alpha >= float(views["mask_threshold"]))
    assert np.isclose(float(views["mask_threshold"]), 0.8)
    assert 0.05 < mask.mean() < 0.6  # the garment fills part of every frame
    assert sorted(set(views["elevation_deg"].tolist())) == [-36.0, 0.0, 36.0]
    normals = views["normals"].astype(np.float32)
    length = np.linalg.norm(normals, axis=-1)
    assert np.allclose(length[mask], 1.0, atol=2e-2)
    # Normals face the camera that sees them: n . (camera centre - point) > 0, here checked on the view direction.
    rot = views["world_to_cam"][:, :3, :3]
    forward = rot[:, 2, :]  # camera +z in world
    facing = np.einsum("bhwc,bc->bhw", normals, forward)
    assert (facing[mask] < 0.05).mean() > 0.95


def test_output_views_have_the_named_colour(splats_run):
    views = np.load(splats_run[0] / "views.npz")
    rgb = views["rgb"].astype(np.float64) / 255.0
    median = np.median(rgb[views["mask"]], axis=0)
    spec = json.loads((splats_run[0] / "spec.json").read_text())
    named = np.asarray(spec["colors"][0]["srgb"])
    delta_e = deltaE_ciede2000(rgb2lab(median[None, None]), rgb2lab(named[None, None]))[0, 0]
    assert delta_e <= 10.0


def test_stripes_survive_into_the_gaussian_views(splats_run):
    views = np.load(splats_run[0] / "views.npz")
    front = views["rgb"][8].astype(np.float64) / 255.0  # elevation 0, azimuth 0
    mask = views["mask"][8]
    rows, cols = np.nonzero(mask)
    mid = int(np.median(cols))
    band = front[rows.min() + 8:rows.max() - 8, mid - 10:mid + 10].mean(axis=1)
    redness = band[:, 0]  # red and maroon stripes differ most in the red channel
    spectrum = np.abs(np.fft.rfft((redness - redness.mean()) * np.hanning(len(redness)))) ** 2
    assert spectrum[2:].max() > 10 * np.median(spectrum[2:])


def test_gaussians_ply_reads_back_with_the_final_count(splats_run):
    folder = splats_run[0]
    cloud = read_splat_ply(folder / "gaussians.ply")
    metrics = json.loads((folder / "metrics.json").read_text())["splats"]
    assert len(cloud) == metrics["gaussians_final"]
    assert cloud.sh.shape == (len(cloud), 1, 3)
    assert torch.all((cloud.opacities > 0) & (cloud.opacities < 1))
    lo, hi = cloud.means.min(0).values, cloud.means.max(0).values
    assert float(lo[1]) > 0.4 and float(hi[1]) < 1.05  # around the skirt (y 0.5-0.95 m)


def test_gaussians_spz_holds_the_same_gaussians_in_a_fraction_of_the_bytes(splats_run):
    from pipeline.render.spz import read_spz

    folder = splats_run[0]
    ply, spz = read_splat_ply(folder / "gaussians.ply"), read_spz(folder / "gaussians.spz")
    assert len(spz) == len(ply) and spz.sh.shape == ply.sh.shape
    # within the format's steps: 1/4096 m, 1/255 opacity, 1/16 log scale
    assert (spz.means - ply.means).abs().max() <= 0.5 / 4096 + 1e-6
    assert (spz.opacities - ply.opacities).abs().max() <= 0.5 / 255 + 1e-6
    assert (spz.scales.log() - ply.scales.log()).abs().max() <= 1 / 32 + 1e-5
    assert (folder / "gaussians.spz").stat().st_size < (folder / "gaussians.ply").stat().st_size / 4
