"""guidance=capture: a synthetic capture of a known pleated skirt (not a template), with floaters, a floor, noise and
a trainer's frame, read, cropped, aligned onto the template and run through the Gaussian and deform stages."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import numpy as np
import pytest
import torch
import trimesh
from scipy.spatial import cKDTree

from garment_fixtures import skirt_tube
from pipeline.errors import InvalidInput
from pipeline.guidance.capture.align import align_capture
from pipeline.guidance.capture.crop import CropSettings
from pipeline.guidance.capture.guide import (CaptureOptions, align_settings, check_capture, cropped_capture,
                                             template_samples, transformed)
from pipeline.guidance.capture.io import read_capture, subset
from pipeline.guidance.capture.synthetic import CaptureRecipe, pleated_skirt, synthetic_capture
from pipeline.render.splat_ply import SplatCloud, write_splat_ply

ROOT = Path(__file__).resolve().parents[2]
BODY_HEIGHT_M = 1.6217
"""The reference body's height (pipeline.body.load_body().measurements.height_m): 1% of it is the bar."""


@pytest.fixture(scope="module")
def scene():
    verts, faces, openings = skirt_tube()
    known = pleated_skirt(verts, openings["waist"], openings["hem"], extra_length_m=0.12, flare_m=0.07)
    cloud, info = synthetic_capture(known, CaptureRecipe(gaussians=15000, seed=4))
    return verts, faces, openings, known, cloud, info


def _chamfer_points_mesh(points: np.ndarray, verts: np.ndarray, faces: np.ndarray) -> float:
    samples, _ = trimesh.sample.sample_surface(trimesh.Trimesh(verts, faces, process=False), 20000, seed=1)
    d1, _ = cKDTree(samples).query(points)
    d2, _ = cKDTree(points).query(samples)
    return 0.5 * float(d1.mean() + d2.mean())


def _write(path: Path, cloud: SplatCloud) -> Path:
    write_splat_ply(path, cloud)
    return path


@pytest.mark.parametrize("degree", [0, 1, 2, 3])
def test_reader_takes_every_sh_degree_and_keeps_the_values(tmp_path, scene, degree):
    cloud = scene[4]
    part = subset(cloud, np.arange(300))
    part = SplatCloud(part.means, part.quats, part.scales, part.opacities, part.sh[:, : (degree + 1) ** 2])
    back = read_capture(_write(tmp_path / "scan.bin", part))  # the name's extension is not trusted
    assert back.sh.shape == (300, (degree + 1) ** 2, 3)
    assert torch.allclose(back.means, part.means) and torch.allclose(back.sh, part.sh, atol=1e-6)
    assert torch.allclose(back.opacities, part.opacities, atol=1e-5)
    assert torch.allclose(back.scales, part.scales, rtol=1e-5)


def test_bad_files_are_refused_naming_the_capture_field(tmp_path):
    cases = {"text.ply": b"hello, not a splat\n", "empty.ply": b"", "mesh.obj": b"v 0 0 0\nv 1 0 0\n"}
    for name, payload in cases.items():
        (tmp_path / name).write_bytes(payload)
        with pytest.raises(InvalidInput, match="capture: expected a 3D Gaussian splat") as err:
            read_capture(tmp_path / name)
        assert err.value.field == "capture"
    # a PLY that holds a vertex element with no Gaussians in it
    no_gaussians = tmp_path / "none.ply"
    write_splat_ply(no_gaussians, SplatCloud(torch.zeros(0, 3), torch.zeros(0, 4), torch.ones(0, 3),
                                             torch.zeros(0), torch.zeros(0, 1, 3)))
    with pytest.raises(InvalidInput, match="holds no Gaussians") as err:
        read_capture(no_gaussians)
    assert err.value.field == "capture"
    # a triangle mesh PLY: a vertex element, but none of the 3DGS properties
    mesh_ply = tmp_path / "mesh.ply"
    mesh_ply.write_bytes(trimesh.creation.box().export(file_type="ply"))
    with pytest.raises(InvalidInput, match="capture: missing 3DGS properties"):
        read_capture(mesh_ply)
    # gzip that is not an .spz: whether or not this installation has the codec, the error names the field
    (tmp_path / "junk.spz").write_bytes(gzip.compress(b"not an spz payload"))
    with pytest.raises(InvalidInput) as err:
        read_capture(tmp_path / "junk.spz")
    assert err.value.field == "capture" and err.value.message.startswith("capture: ")


def test_crop_keeps_the_garment_and_drops_floaters_and_the_floor(scene):
    cloud, info = scene[4], scene[5]
    garment, report = cropped_capture(cloud, CropSettings())
    n_surface = info["surface"]
    surface_ids = set(range(n_surface))
    # which input Gaussians survived: match kept centres back to the input (exact copies)
    _, ids = cKDTree(cloud.means.numpy()).query(garment.means.numpy())
    kept = set(ids.tolist())
    assert len(kept & surface_ids) >= 0.99 * n_surface
    assert len(kept - surface_ids) <= 0.002 * n_surface  # floaters and floor gone
    assert report.counts["input"] == len(cloud) and report.counts["garment"] == len(garment)


def test_a_scene_without_a_garment_is_refused(tmp_path, scene):
    cloud, info = scene[4], scene[5]
    background = np.arange(info["surface"], len(cloud))  # the floaters and the floor only
    path = _write(tmp_path / "room.ply", subset(cloud, background))
    with pytest.raises(InvalidInput, match="no garment-sized object") as err:
        check_capture(path, {"guidance": "capture"})
    assert err.value.field == "capture"


def test_alignment_recovers_the_trainers_frame(scene):
    verts, faces, _, known, cloud, info = scene
    garment, _ = cropped_capture(cloud, CropSettings())
    alignment = align_capture(garment.means.double().numpy(), template_samples(verts, faces, 20000, 0),
                              align_settings(CaptureOptions()))
    true_scale = 1.0 / info["units_per_m"]
    assert abs(alignment.similarity.scale / true_scale - 1) < 0.02
    true_up = info["rotation"] @ np.array([0.0, 1.0, 0.0])
    assert np.degrees(np.arccos(np.clip(true_up @ alignment.up_in_capture, -1, 1))) < 6.0
    aligned = transformed(garment, alignment.similarity)
    chamfer = _chamfer_points_mesh(aligned.means.double().numpy(), known.vertices_m, known.faces)
    assert chamfer <= 0.01 * BODY_HEIGHT_M


def test_overrides_are_used_and_bad_values_named(scene):
    verts, faces, _, known, cloud, info = scene
    garment, _ = cropped_capture(cloud, CropSettings())
    up = info["rotation"] @ np.array([0.0, 1.0, 0.0])
    scale = 1.0 / info["units_per_m"]
    options = CaptureOptions(up=",".join(f"{c:.6f}" for c in up), scale=scale, offset_m="0,0.05,0")
    alignment = align_capture(garment.means.double().numpy(), template_samples(verts, faces, 20000, 0),
                              align_settings(options))
    assert alignment.similarity.scale == pytest.approx(scale)
    assert alignment.up_in_capture @ up > np.cos(np.radians(2.0))
    plain = align_capture(garment.means.double().numpy(), template_samples(verts, faces, 20000, 0),
                          align_settings(CaptureOptions(up=options.up, scale=scale)))
    shift = alignment.similarity.translation - plain.similarity.translation
    assert np.allclose(shift, [0, 0.05, 0], atol=1e-9)
    for bad, field in [(CaptureOptions(up="sideways"), "capture.up"), (CaptureOptions(scale=-1.0), "capture.scale"),
                       (CaptureOptions(offset_m="1,2"), "capture.offset_m"),
                       (CaptureOptions(anchor="bottom"), "capture.anchor")]:
        with pytest.raises(InvalidInput) as err:
            align_settings(bad)
        assert err.value.field == field


def test_cli_refuses_a_bad_capture_before_any_stage_runs(tmp_path, capsys):
    from pipeline.cli import main

    bad = tmp_path / "scan.ply"
    bad.write_text("this is not a splat\n")
    out = tmp_path / "out"
    code = main(["generate", "a red skirt", "--out", str(out), "--option", "guidance=capture",
                 "--option", f"capture={bad}"])
    assert code == 2
    assert "garmentdreamer: error: capture: expected a 3D Gaussian splat" in capsys.readouterr().err
    assert not (out / "spec.json").exists()  # refused up front: no stage ran
    assert main(["generate", "a red skirt", "--out", str(out), "--option", "guidance=capture"]) == 2
    assert "capture: guidance=capture needs a capture file" in capsys.readouterr().err
    assert main(["generate", "a red skirt", "--out", str(out), "--option", f"capture={tmp_path / 'nope.ply'}",
                 "--option", "guidance=capture"]) == 2
    assert "capture: no such file" in capsys.readouterr().err


def _template_folder(folder: Path, verts, faces, openings) -> Path:
    from garment_fixtures import make_spec
    from pipeline.template.io import write_template_ply

    folder.mkdir(parents=True, exist_ok=True)
    (folder / "spec.json").write_text(make_spec().to_json())
    write_template_ply(folder / "template.ply", verts, faces)
    doc = {"category": "skirt", "openings": [{"label": k, "loop": [int(i) for i in v]} for k, v in openings.items()]}
    (folder / "template.openings.json").write_text(json.dumps(doc))
    return folder


@pytest.fixture(scope="module")
def capture_run(tmp_path_factory, scene):
    """The splats stage (guidance=capture) and a reduced deform stage, through the runner, on the cone template."""
    import pipeline.deform.stage as deform_stage
    from pipeline.presets import DeformConfig
    from pipeline.registry import get_stage
    from pipeline.runner import run_one_stage
    from pipeline.stage import JobParams

    verts, faces, openings, known, cloud, info = scene
    folder = _template_folder(tmp_path_factory.mktemp("capture"), verts, faces, openings)
    write_splat_ply(folder / "capture.ply", cloud)
    params = JobParams(prompt="a red skirt", seed=0, options={"guidance": "capture", "capture": "capture.ply"})
    run_one_stage(get_stage("splats"), folder, params)
    # The deformer at a reduced budget (the preset's is bench.capture's): enough to show the capture moves it.
    reduced = DeformConfig(render_size_px=80, coarse_iterations=60, fine_iterations=30, coarse_views_per_step=4,
                           fine_views_per_step=4, shader_hidden=32)
    original = deform_stage.deform_config
    deform_stage.deform_config = lambda ctx: reduced
    try:
        run_one_stage(get_stage("deform"), folder, params)
    finally:
        deform_stage.deform_config = original
    return folder, known, info


def test_capture_job_writes_the_aligned_capture_as_the_gaussians_and_its_views(capture_run):
    folder, known, info = capture_run
    metrics = json.loads((folder / "metrics.json").read_text())["splats"]
    assert metrics["fitted"] is False and metrics["guidance"]["kind"] == "capture"
    gaussians = read_capture(folder / "gaussians.ply")
    assert len(gaussians) == metrics["gaussians_final"] == metrics["guidance"]["gaussians_kept"]
    assert gaussians.sh.shape[1] == 1  # band 0 only (see the plug-in's doc)
    chamfer = _chamfer_points_mesh(gaussians.means.double().numpy(), known.vertices_m, known.faces)
    assert chamfer <= 0.01 * BODY_HEIGHT_M
    with np.load(folder / "views.npz") as views:
        assert views["rgb"].shape[0] == 24 and 0.05 < views["mask"].mean() < 0.8
        red = views["rgb"][views["mask"]].astype(float).mean(0)
        assert red[0] > 1.5 * red[1]  # the capture's red, not the embedded guide's


def test_deformed_garment_is_within_one_percent_of_body_height_with_its_openings(capture_run):
    from pipeline.deform.metrics import surface_distance
    from pipeline.geometry import boundary_loops
    from pipeline.splats.stage import read_openings
    from pipeline.template.io import read_template_ply

    folder, known, _ = capture_run
    chamfer = {}
    for name in ("template", "fine"):
        v, f = read_template_ply(folder / f"{name}.ply")
        chamfer[name] = surface_distance(v, f, known.vertices_m, known.faces)["chamfer_m"]
    assert chamfer["fine"] <= 0.01 * BODY_HEIGHT_M
    assert chamfer["fine"] < 0.85 * chamfer["template"]  # the capture, not the template, shaped it
    v, f = read_template_ply(folder / "fine.ply")
    openings = read_openings(folder / "fine.openings.json")
    assert sorted(openings) == ["hem", "waist"]
    loops = {frozenset(loop.tolist()) for loop in boundary_loops(f)}
    assert all(frozenset(loop.tolist()) in loops for loop in openings.values())
    assert len(loops) == 2


def test_the_plugin_renders_scores_and_colours_from_the_aligned_capture(capture_run):
    from pipeline.guidance.base import RenderedViews
    from pipeline.guidance.registry import guidance_from_job
    from pipeline.presets import get_preset
    from pipeline.render.cameras import paper_views
    from pipeline.splats.stage import load_scene

    folder, known, _ = capture_run
    scene = load_scene(folder, 0)
    guide = guidance_from_job({"guidance": "capture", "capture": "capture.ply", "capture.min_opacity": "0.1"},
                              scene, get_preset("draft"))
    assert guide.metrics()["kind"] == "capture" and guide.rasterize_mode == "classic"
    centre = tuple(float(c) for c in known.vertices_m.mean(0))
    cameras = paper_views(2.2, 40.0, 48, target=centre)[[0, 9]]
    target = guide.reference_views(cameras)
    assert 0.05 < float(target.alpha.mean()) < 0.9
    same = guide.loss(RenderedViews(cameras, target.rgb.clone(), target.alpha.clone()), 0.5)
    assert float(same.total) == pytest.approx(0.0, abs=1e-7)
    shifted = guide.loss(RenderedViews(cameras, target.rgb.roll(6, dims=2), target.alpha.roll(6, dims=2)), 0.5)
    assert float(shifted.total) > 0.01
    on_garment = known.vertices_m[:: max(1, len(known.vertices_m) // 500)]
    colours = guide.surface_rgb(on_garment, np.zeros_like(on_garment))
    assert colours.shape == (len(on_garment), 3)
    assert np.median(colours[:, 0]) > 0.5 > np.median(colours[:, 1])  # the capture's red


def test_an_spz_capture_is_read_through_the_codec(tmp_path, scene):
    spz = pytest.importorskip("pipeline.render.spz", reason="the .spz codec (issue 18, item 4) is not merged yet")
    cloud = subset(scene[4], np.arange(6000))
    spz.write_spz(tmp_path / "scan.bin", cloud)  # told apart by its gzip bytes, not its name
    summary = check_capture(tmp_path / "scan.bin", {"guidance": "capture"})
    assert summary["format"] == "spz" and summary["gaussians"] == 6000
    back = read_capture(tmp_path / "scan.bin")
    assert float((back.means - cloud.means).abs().max()) < 1e-3 * float(cloud.means.abs().max())


@pytest.fixture(scope="module")
def top_scene():
    """The sewn t-shirt on the reference body, and a known top 18 mm looser than it, in folds, on a finer mesh."""
    from pipeline.guidance.capture.synthetic import loose_top
    from tests.sewn_garments import sewn_garment

    tee = sewn_garment("a red t-shirt")
    known = loose_top(tee.vertices, tee.faces, {o.label: o.loop for o in tee.openings})
    cloud, info = synthetic_capture(known, CaptureRecipe(gaussians=15000, seed=4))
    return tee, known, cloud, info


def test_a_top_with_its_scale_given_hangs_from_the_templates_shoulders(top_scene):
    """A looser top's own size says nothing of the body's (its ease makes it wider everywhere, shoulders included:
    left to estimate its scale it comes out ~20% small, BENCHMARKS.md Capture), so the scale is given, as from a
    capture app that exports metres; the rotation and position are still found: up within 6 deg, the top's
    shoulders at the template's, within 1% of the body height of the known top. (On the sewn t-shirt, whose neck
    dips lower at the front than at the back, the ICP settles this capture 5.3 deg leaning forwards, 11.8 mm
    Chamfer; other capture seeds 5.2 and 2.8 deg. The distance-field tee it was measured on first came within 3.)"""
    tee, known, cloud, info = top_scene
    garment, _ = cropped_capture(cloud, CropSettings())
    true_scale = 1.0 / info["units_per_m"]
    alignment = align_capture(garment.means.double().numpy(), template_samples(tee.vertices, tee.faces, 20000, 0),
                              align_settings(CaptureOptions(scale=true_scale)))
    true_up = info["rotation"] @ np.array([0.0, 1.0, 0.0])
    assert np.degrees(np.arccos(np.clip(true_up @ alignment.up_in_capture, -1, 1))) < 6.0
    aligned = transformed(garment, alignment.similarity).means.double().numpy()
    assert abs(aligned[:, 1].max() - known.vertices_m[:, 1].max()) < 0.005
    assert _chamfer_points_mesh(aligned, known.vertices_m, known.faces) <= 0.01 * BODY_HEIGHT_M
    # the whole-shape fit, the other anchor, lets the top sink: its shoulders end up under the template's
    whole = align_capture(garment.means.double().numpy(), template_samples(tee.vertices, tee.faces, 20000, 0),
                          align_settings(CaptureOptions(scale=true_scale, anchor="whole")))
    sunk = transformed(garment, whole.similarity).means.double().numpy()
    assert known.vertices_m[:, 1].max() - sunk[:, 1].max() > 0.01
