import json

import numpy as np
import pytest
import trimesh
from PIL import Image

import pipeline.deform.stage as deform_stage
from pipeline.presets import DeformConfig
from pipeline.deform.guidance import write_views
from pipeline.deform.known_garment import detailed_garment, render_guidance
from pipeline.deform.metrics import surface_distance
from pipeline.geometry import boundary_loops
from pipeline.errors import InvalidInput
from pipeline.geometry.intersections import self_intersection_count
from pipeline.geometry.quality import min_angle_deg
from pipeline.geometry.topology import is_connected_manifold_with_boundary
from pipeline.render.cameras import paper_views
from pipeline.stage import JobParams, StageContext

from .meshes import tube

TINY = DeformConfig(
    render_size_px=48, coarse_iterations=24, fine_iterations=16, coarse_views_per_step=3, fine_views_per_step=3,
    shader_hidden=32,
)


def _write_inputs(workdir):
    verts, faces = tube(n_around=24, n_rows=10, radius=0.25, height=0.6)
    verts[:, 1] += 1.0  # garments sit on the body, not at the origin
    trimesh.Trimesh(verts, faces, process=False).export(workdir / "template.ply")
    loops = boundary_loops(faces)
    by_height = sorted(loops, key=lambda loop: verts[loop, 1].mean())
    labelled = {"waist": by_height[-1], "hem": by_height[0]}
    doc = {"category": "skirt", "openings": [{"label": k, "loop": v.tolist()} for k, v in labelled.items()]}
    (workdir / "template.openings.json").write_text(json.dumps(doc))
    known_v, known_f = detailed_garment(verts, faces)
    cams = paper_views(2.0, 30.0, 64, target=(0.0, 1.0, 0.0))
    write_views(workdir / "views.npz", render_guidance(known_v, known_f, cams))
    return verts, faces, known_v, known_f


@pytest.fixture(scope="module")
def deformed(tmp_path_factory):
    workdir = tmp_path_factory.mktemp("deform")
    template_v, template_f, known_v, known_f = _write_inputs(workdir)
    events = []
    ctx = StageContext(workdir=workdir, params=JobParams(prompt="a skirt", seed=3), stage_name="deform",
                       on_event=events.append)
    original = deform_stage.deform_config
    deform_stage.deform_config = lambda c: deform_stage.without_losses(TINY, deform_stage.losses_switched_off(
        dict(c.params.options)))
    try:
        result = deform_stage.run_deform(ctx)
    finally:
        deform_stage.deform_config = original
    return workdir, result, events, (template_v, template_f, known_v, known_f)


def test_stage_writes_both_meshes_openings_and_previews(deformed):
    workdir, result, events, _ = deformed
    for name in result.files:
        assert (workdir / name).is_file(), name
    assert {e["artifact"] for e in events if e["type"] == "preview"} == {"coarse_normals.png", "fine_normals.png"}
    progress = [e["progress"] for e in events if e["type"] == "progress"]
    assert progress == sorted(progress) and progress[-1] == 1.0
    preview = np.asarray(Image.open(workdir / "fine_normals.png"))
    assert preview.shape == (256, 256, 3)
    garment_px = (preview < 250).any(-1)
    assert 0.05 < garment_px.mean() < 0.9


@pytest.mark.parametrize("name", ["coarse", "fine"])
def test_output_mesh_is_a_connected_manifold_with_the_labelled_openings(deformed, name):
    workdir, _, _, _ = deformed
    mesh = trimesh.load(workdir / f"{name}.ply", process=False, force="mesh")
    verts, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    assert is_connected_manifold_with_boundary(verts, faces)
    doc = json.loads((workdir / f"{name}.openings.json").read_text())
    assert doc["category"] == "skirt"
    assert sorted(o["label"] for o in doc["openings"]) == ["hem", "waist"]
    loops = {frozenset(map(int, l)) for l in boundary_loops(faces)}
    assert {frozenset(o["loop"]) for o in doc["openings"]} == loops
    by_label = {o["label"]: np.asarray(o["loop"]) for o in doc["openings"]}
    assert verts[by_label["waist"], 1].mean() > verts[by_label["hem"], 1].mean()
    assert min_angle_deg(verts, faces) >= 15.0
    assert self_intersection_count(verts, faces) == 0


def test_fine_mesh_is_closer_to_the_known_garment_than_the_template(deformed):
    workdir, result, _, (template_v, template_f, known_v, known_f) = deformed
    fine = trimesh.load(workdir / "fine.ply", process=False, force="mesh")
    before = surface_distance(template_v, template_f, known_v, known_f, count=5000)
    after = surface_distance(np.asarray(fine.vertices), np.asarray(fine.faces), known_v, known_f, count=5000)
    # 0.85: the coarse mask weight went 2 -> 0.5 (silhouettes show the relief's envelope; presets.DeformConfig), and
    # this known garment's centimetre hem flare is reached less far in TINY's 24 coarse steps (18% here, was > 20%).
    assert after["chamfer_m"] < 0.85 * before["chamfer_m"]
    assert result.metrics["fine"]["manifold"] is True
    assert set(result.metrics["opening_perimeter_m"]["fine"]) == {"waist", "hem"}


def test_losses_can_be_switched_off_by_name_and_unknown_names_are_refused():
    assert deform_stage.losses_switched_off({"deform.off": "hole, shading"}) == ("hole", "shading")
    config = deform_stage.without_losses(DeformConfig(), ("hole", "laplacian"))
    assert config.fine_weights.hole == 0.0 and config.fine_weights.laplacian == 0.0
    assert config.coarse_weights.laplacian == 0.0 and config.coarse_weights.mask == 0.5
    with pytest.raises(InvalidInput) as err:
        deform_stage.losses_switched_off({"deform.off": "holes"})
    assert err.value.field == "options.deform.off" and "holes" in err.value.message
