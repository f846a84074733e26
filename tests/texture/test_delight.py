"""The texture stage holds albedo: on a tube whose views are lit by a light the stage does not know, the baked
texture is nearer the known colour field than the lit colours are; and the stage hands on one flat colour where
the texture does worse than that on the held-out views."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import torch
import trimesh
from PIL import Image

from texture_scenes import field_views, open_tube, print_colour, ring_cameras, stripe_colour, write_stage_inputs
from pipeline import presets
from pipeline.guidance.base import GuidanceTruth
from pipeline.guidance.scoring import texture_scores
from pipeline.stage import JobParams, StageContext
from pipeline.texture.bake import bake_texture
from pipeline.texture.stage import choose_texture, run_texture
from pipeline.texture.uv import unwrap
from pipeline.texture.views import ViewSet


class PrintTruth(GuidanceTruth):
    """The tube and the print its lit views show, as a scoring truth."""

    def albedo_srgb(self, points_m, footprint_m=None):
        return print_colour(points_m).double().numpy()


def _scores(folder) -> dict:
    mesh = trimesh.load(folder / "textured.ply", process=False, force="mesh")
    texture = np.asarray(Image.open(folder / "texture.png").convert("RGB"), dtype=np.float32) / 255.0
    vertices, faces, _ = open_tube()
    return texture_scores(np.asarray(mesh.vertices), np.asarray(mesh.faces), np.asarray(mesh.visual.uv), texture,
                          PrintTruth(vertices, faces), count=20000)


@pytest.fixture(scope="module")
def lit_tube(tmp_path_factory):
    """The stage on the lit tube twice (a quick draft, 200 steps of 8192 pixels, 256²): lit colours baked as they
    are (``delight=off``, what the stage did before) and the views' lighting divided out (the default). At 80
    steps the delit fit's albedo score spread over 24-33 dB from run to run (the lit one's 28.1-28.6): too short a
    fit to say which is nearer; at 200 it was 34.5-35.8 dB in three runs."""
    draft = presets.PRESETS["draft"]
    out = {}
    for mode in ("off", "views"):
        folder = tmp_path_factory.mktemp(f"lit_tube_{mode}")
        write_stage_inputs(folder, lit=True)
        quick = dataclasses.replace(draft.texture, iterations=200, pixels_per_step=8192, texture_size_px=256,
                                    turntable_frames=4,
                                    turntable_size_px=48, normal_map=False, delight=mode)
        with pytest.MonkeyPatch.context() as patch:
            patch.setitem(presets.PRESETS, "draft", dataclasses.replace(draft, texture=quick))
            ctx = StageContext(workdir=folder, params=JobParams(prompt="a striped skirt"), stage_name="texture")
            out[mode] = (run_texture(ctx).metrics, _scores(folder))
    return out


def test_the_delit_texture_is_nearer_the_albedo_than_the_lit_one(lit_tube):
    (lit_metrics, lit), (delit_metrics, delit) = lit_tube["off"], lit_tube["views"]
    assert delit["psnr_vs_albedo_db"] > lit["psnr_vs_albedo_db"] + 4.0, (lit, delit)
    assert delit["psnr_vs_albedo_db"] > delit["flat_colour_psnr_vs_albedo_db"] + 8.0
    # Relit by what it fitted, it still matches the lit views it never saw (within the light model's error: the
    # degree-4 shading is not the studio's; 1.2 dB under the lit bake in one run of five at 200 steps, 3.1 dB in one
    # run of the suite in two processes: the fit's pixel batches make it spread run to run)
    assert delit_metrics["held_out_psnr_db"] > lit_metrics["held_out_psnr_db"] - 4.0
    light = delit_metrics["lighting"]
    assert light["delight"] == "views" and light["degree"] == 4 and len(light["coefficients"]) == 35
    assert light["shade_p95"] / light["shade_p5"] > 1.3  # the studio light's spread, found
    assert lit_metrics["lighting"] == {"delight": "off"}


def test_the_stage_hands_on_the_texture_where_it_beats_the_flat_colour(lit_tube):
    for metrics, _ in lit_tube.values():
        check = metrics["self_check"]
        assert metrics["handed_on"] == "texture" and metrics["kept_input"] is False
        assert check["texture"]["held_out_psnr_db"] > check["flat"]["held_out_psnr_db"] + 3.0
        assert metrics["held_out_psnr_db"] == pytest.approx(check["texture"]["held_out_psnr_db"], abs=1e-3)


def test_a_texture_worse_than_its_mean_colour_is_replaced_by_it():
    vertices, faces, _ = open_tube()
    mesh = unwrap(vertices, faces, 128, 4)
    cams = ring_cameras(4, 64, azimuth_offset_deg=20.0)
    rgb, coverage = field_views(vertices, faces, cams)
    held_out = ViewSet(cams, rgb, coverage.float())
    both = coverage > 0
    right, filled = bake_texture(lambda p: stripe_colour(p).numpy(), mesh, 128, 4)
    handed, image, right_figures = choose_texture(mesh, right, filled, held_out, None, both)
    assert handed == "texture" and image is right
    noise = np.random.default_rng(0).uniform(0, 1, right.shape).astype(np.float32)  # colour nowhere near
    handed, image, figures = choose_texture(mesh, noise, filled, held_out, None, both)
    assert handed == "flat" and figures["flat"]["held_out_psnr_db"] > figures["texture"]["held_out_psnr_db"]
    assert np.allclose(image, image[0, 0]) and np.allclose(image[0, 0], noise[filled].mean(0), atol=1 / 255)
    # Scored under the views' shading where there is one: these views are unlit, so a shade of 0.8 costs dB.
    shaded = choose_texture(mesh, right, filled, held_out, torch.full(coverage.shape, 0.8), both)[2]
    assert shaded["texture"]["held_out_psnr_db"] < right_figures["texture"]["held_out_psnr_db"] - 3.0
