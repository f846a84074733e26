"""The export stage end to end on a mesh written as the template stage writes it, and its choice of mesh."""

from __future__ import annotations

import json

import numpy as np
import pygltflib
import pytest
import trimesh
from PIL import Image

from export_meshes import write_template
from pipeline.errors import InvalidInput, MissingArtifact
from pipeline.export.mesh_source import MESH_SOURCES, boundary_loops, choose_source, load_garment, read_openings
from pipeline.export.stage import run_export
from pipeline.export.validate import validator_available
from pipeline.parse.colors import srgb_to_linear
from pipeline.parse.parser import parse_prompt
from pipeline.stage import JobParams, StageContext


def _ctx(folder, prompt="a red t-shirt"):
    (folder / "spec.json").write_text(parse_prompt(prompt).to_json(), encoding="utf-8")
    return StageContext(workdir=folder, params=JobParams(prompt=prompt), stage_name="export")


def test_export_writes_every_file_and_reports_it(tube, tmp_path):
    vertices, faces, rims = tube
    write_template(tmp_path, vertices, faces, rims)
    ctx = _ctx(tmp_path)
    events = []
    ctx.on_event = events.append
    result = run_export(ctx)

    assert set(result.files) == {"garment.glb", "garment.obj", "garment.mtl", "garment_obj.zip", "preview.png"}
    m = result.metrics
    assert (m["source"], m["vertices"], m["faces"]) == ("template.ply", len(vertices), len(faces))
    assert m["openings"] == 2 and m["opening_labels"] == ["hem", "waist"] and m["boundary_loops"] == 2
    for name, key in (("garment.glb", "glb_bytes"), ("garment.obj", "obj_bytes"), ("preview.png", "preview_bytes"),
                      ("garment_obj.zip", "obj_zip_bytes")):
        assert (tmp_path / name).stat().st_size == m[key]
    if validator_available():
        assert m["gltf_errors"] == 0 and m["gltf_warnings"] == 0
    assert {"type": "preview", "stage": "export", "artifact": "preview.png"} in events

    gltf = pygltflib.GLTF2().load(str(tmp_path / "garment.glb"))
    red_linear = srgb_to_linear((1.0, 0.0, 0.0))
    assert gltf.materials[0].pbrMetallicRoughness.baseColorFactor == pytest.approx([*red_linear, 1.0])
    openings = {o["label"]: o for o in gltf.nodes[0].extras["openings"]}
    assert set(openings) == {"hem", "waist"}
    assert openings["waist"]["vertices"] == [int(i) for i in rims["waist"]]
    assert openings["waist"]["center"][1] == pytest.approx(vertices[rims["waist"], 1].mean(), abs=1e-6)
    assert openings["hem"]["perimeter_m"] == pytest.approx(2 * np.pi * 0.2, rel=0.01)

    obj = trimesh.load(tmp_path / "garment.obj", process=False, force="mesh")
    assert (len(obj.vertices), len(obj.faces)) == (len(vertices), len(faces))
    image = np.asarray(Image.open(tmp_path / "preview.png").convert("RGB"))
    size = ctx.preset.export.preview_size_px
    assert image.shape == (size, size, 3)
    # Red garment on the reference body: many pixels are strongly red.
    red = (image[..., 0] > 100) & (image[..., 1] < 40) & (image[..., 2] < 40)
    assert red.sum() > 0.05 * size * size
    assert m["preview_garment_pixels"] > 0.05 * size * size


def test_the_most_refined_mesh_wins(tube, tmp_path):
    vertices, faces, rims = tube
    write_template(tmp_path, vertices, faces, rims)
    assert choose_source(tmp_path).mesh_file == "template.ply"
    write_template(tmp_path, vertices * 1.01, faces, rims, stem="fine")
    assert choose_source(tmp_path).mesh_file == "fine.ply"
    assert MESH_SOURCES[-1].mesh_file == "template.ply"
    assert np.allclose(load_garment(tmp_path).vertices, vertices * 1.01)


def test_missing_mesh_is_a_clear_error(tmp_path):
    with pytest.raises(MissingArtifact) as info:
        choose_source(tmp_path)
    assert "template.ply" in info.value.message


def test_unlabelled_openings_are_found_from_the_boundary(tube, tmp_path):
    vertices, faces, _ = tube
    trimesh.Trimesh(vertices, faces, process=False).export(tmp_path / "template.ply")
    mesh = load_garment(tmp_path)
    assert sorted(mesh.openings) == ["opening_1", "opening_2"]
    assert sorted(len(loop) for loop in mesh.openings.values()) == [32, 32]


def test_boundary_loops_are_ordered_rims(tube):
    vertices, faces, rims = tube
    loops = boundary_loops(faces)
    assert len(loops) == 2
    for loop in loops:
        steps = np.linalg.norm(vertices[loop] - vertices[np.roll(loop, -1)], axis=1)
        assert steps.max() < 0.05  # consecutive vertices are neighbours on the rim, closing the loop
    assert {frozenset(map(int, loop)) for loop in loops} == {frozenset(map(int, r)) for r in rims.values()}


@pytest.mark.parametrize(
    "payload",
    [
        {"neck": [0, 1, 2, 3]},
        {"openings": {"neck": [0, 1, 2, 3]}},
        {"openings": [{"label": "neck", "vertices": [0, 1, 2, 3]}]},
        {"openings": {"neck": {"vertex_ids": [0, 1, 2, 3]}}},
        # what pipeline.template writes
        {"category": "t-shirt", "convention": "...", "openings": [
            {"label": "neck", "loop": [0, 1, 2, 3], "perimeter_m": 0.4, "center_m": [0.0, 1.5, 0.0]}]},
    ],
)
def test_openings_file_shapes(tmp_path, payload):
    (tmp_path / "o.json").write_text(json.dumps(payload))
    openings = read_openings(tmp_path / "o.json", vertex_count=10)
    assert list(openings) == ["neck"] and openings["neck"].tolist() == [0, 1, 2, 3]


def test_openings_out_of_range_are_refused(tmp_path):
    (tmp_path / "template.openings.json").write_text(json.dumps({"neck": [0, 1, 99]}))
    with pytest.raises(InvalidInput) as info:
        read_openings(tmp_path / "template.openings.json", vertex_count=10)
    assert info.value.field == "template.openings.json" and "neck" in info.value.message
