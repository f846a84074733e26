"""The texture stage end to end on a tube with a known colour field: files, fidelity, seams, exports."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import trimesh
from PIL import Image

from texture_scenes import open_tube, stripe_colour, write_stage_inputs
from pipeline import presets
from pipeline.export.mesh_source import boundary_loops
from pipeline.stage import JobParams, StageContext
from pipeline.texture.stage import run_texture


@pytest.fixture(scope="module")
def textured(tmp_path_factory):
    """The stage run once on the tube (a quick draft: 120 steps, 256² texture): its folder and result. Its views
    are the colour field unlit, and that field drifts round the tube (with the normal), which a lighting fit would
    take for light: the lighting stays in (``delight=off``); tests/texture/test_delight.py lights its views."""
    folder = tmp_path_factory.mktemp("texture_stage")
    write_stage_inputs(folder)
    draft = presets.PRESETS["draft"]
    quick = dataclasses.replace(draft.texture, iterations=120, texture_size_px=256, turntable_frames=6,
                                turntable_size_px=64, delight="off")
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(presets.PRESETS, "draft", dataclasses.replace(draft, texture=quick))
        ctx = StageContext(workdir=folder, params=JobParams(prompt="a striped skirt"), stage_name="texture")
        return folder, run_texture(ctx)


def test_stage_writes_a_textured_mesh_that_matches_held_out_views(textured):
    stage_folder, result = textured
    m = result.metrics
    assert set(result.files) == {"textured.ply", "textured.openings.json", "texture.png", "netf.pt",
                                 "turntable.webp", "texture_normal.png"}
    assert m["held_out_views"] == 4 and m["train_views"] == 20
    assert m["held_out_psnr_db"] >= 26.0, m
    assert m["held_out_psnr_db"] > m["held_out_psnr_field_db"] - 3.0  # the 8-bit bake keeps the field's detail
    assert m["vsd_steps"] == 0  # embedded guidance: no refinement
    assert m["fit_mse_last"] < 0.1 * m["fit_mse_first"]
    # Seams: the jump across chart borders stays of the order of the jump between texels inside a chart.
    assert m["seam_ratio"] < 2.0, m

    mesh = trimesh.load(stage_folder / "textured.ply", process=False, force="mesh")
    uv = np.asarray(mesh.visual.uv)
    assert uv.shape == (len(mesh.vertices), 2) and uv.min() >= 0 and uv.max() <= 1
    welded = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)  # merge the seam copies
    assert len(boundary_loops(np.asarray(welded.faces))) == 2  # still the tube's two openings
    openings = json.loads((stage_folder / "textured.openings.json").read_text())
    assert openings["category"] == "skirt"
    for record in openings["openings"]:
        assert np.allclose(np.asarray(mesh.vertices)[record["loop"]][:, 1].std(), 0, atol=1e-6)  # a rim is flat

    texture = np.asarray(Image.open(stage_folder / "texture.png"))
    assert texture.shape == (256, 256, 3)
    # The views' normals are the tube's own: the normal map must add (almost) nothing to the mesh's shading.
    assert m["normal_seen_share"] > 0.9 and m["normal_tilt_deg_median"] < 2.0, m
    normal_map = np.asarray(Image.open(stage_folder / "texture_normal.png"))
    assert normal_map.shape == (256, 256, 3) and np.median(normal_map[..., 2]) >= 254
    with Image.open(stage_folder / "turntable.webp") as anim:
        assert anim.n_frames == 6 and anim.is_animated


def test_export_embeds_the_baked_texture(textured):
    from pipeline.export.stage import run_export
    from pipeline.export.validate import validator_available
    from pipeline.parse.parser import parse_prompt

    folder, _ = textured
    (folder / "spec.json").write_text(parse_prompt("a striped skirt").to_json())
    result = run_export(StageContext(workdir=folder, params=JobParams(prompt="a striped skirt"), stage_name="export"))
    assert result.metrics["source"] == "textured.ply" and result.metrics["textured"] is True
    assert (folder / "garment.png").read_bytes() == (folder / "texture.png").read_bytes()
    assert (folder / "garment_normal.png").read_bytes() == (folder / "texture_normal.png").read_bytes()
    assert result.metrics["normal_mapped"] is True
    glb = trimesh.load(folder / "garment.glb", force="mesh", process=False)
    assert glb.visual.uv.shape == (len(glb.vertices), 2)
    if validator_available():
        assert result.metrics["gltf_errors"] == 0 and result.metrics["gltf_warnings"] == 0, result.metrics


def test_saved_field_loads_back_with_the_same_colours(textured):
    from pipeline.texture.field import TextureField, load_field

    folder, _ = textured
    field = load_field(folder / "netf.pt", presets.PRESETS["draft"].texture)
    points, _, _ = open_tube()
    # The loaded field is the fitted one: near the known colours, where an unfitted field is far off.
    error = np.median(np.abs(field.colours(points) - stripe_colour(points).numpy()))
    fresh = TextureField.around(points, presets.PRESETS["draft"].texture)
    fresh_error = np.median(np.abs(fresh.colours(points) - stripe_colour(points).numpy()))
    assert error < 0.05 and error < 0.3 * fresh_error
