"""Sewn garments drape: trousers cut and sewn by the template stage walk without crossing the body (their hems
rest on the instep, where the engine's 3 mm contact let the body's edges through the cloth), and the drape keeps
their interfaced waistband stiffer than the fabric, and a blazer's pressed lapel creases softer, on the mesh it is
given as on another mesh of the same garment."""

import numpy as np
import pytest

from pipeline.body import load_body
from pipeline.drape.checks import mesh_edges
from pipeline.drape.drape import DrapeConfig, DrapeRequest, contact_radius_m, drape_garment
from pipeline.drape.interfacing import face_bend_scale, face_stretch_scale
from pipeline.parse.parser import parse_prompt
from pipeline.pattern.design import KIND_EXAMPLES
from pipeline.pattern.sewing import INTERFACED_STRETCH_SCALE, interfacing_scale
from pipeline.presets import get_preset
from pipeline.template.io import write_template_ply
from pipeline.template.sewn import (FACE_BEND_KEY, PANELS_NAME, sew_template, template_bend_scale,
                                    write_sewn_extras)


@pytest.fixture(scope="module")
def trousers():
    return sew_template(parse_prompt(KIND_EXAMPLES["trousers"]), 1, get_preset("draft").template, load_body())


def _band_faces(t) -> np.ndarray:
    bands = [t.pattern.panel_index("band_front"), t.pattern.panel_index("band_back")]
    return np.isin(t.sewn.garment.face_panel, bands)


def _band_vertices(t) -> np.ndarray:
    return np.unique(t.faces[_band_faces(t)])


@pytest.mark.slow
def test_sewn_trousers_walk_without_crossing_the_body(trousers):
    t = trousers
    result = drape_garment(t.vertices, t.faces, DrapeRequest(motion="walk", seconds=0.5), DrapeConfig())
    assert result.summary["max_garment_body_intersections"] == 0
    assert result.summary["max_garment_self_intersections"] == 0
    # the draft's 2.5 cm edges need more than the engine's 3 mm
    assert result.summary["contact_radius_m"]["median"] > 0.003
    # the band stays near the waist it was sewn at
    band = _band_vertices(t)
    assert abs(result.rest_garment_m[band, 1].max() - t.vertices[band, 1].max()) < 0.03


def test_a_finer_mesh_gets_the_engines_own_contact_radius(trousers):
    import trimesh

    t = trousers
    fine_vertices, fine_faces = trimesh.remesh.subdivide(t.vertices, t.faces)
    coarse, fine = contact_radius_m(t.vertices, t.faces, DrapeConfig()), contact_radius_m(fine_vertices, fine_faces,
                                                                                          DrapeConfig())
    assert np.median(fine) == 0.003 < np.median(coarse)
    assert fine.max() < coarse.max()
    assert np.all(contact_radius_m(t.vertices, t.faces, DrapeConfig(contact_radius_m=0.004)) == 0.004)


def _subdivided(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each face split in four at its edges' midpoints, and each new face's parent: another mesh of the same
    surface, as the deformer's remesh hands the drape."""
    import trimesh

    fine_vertices, fine_faces, index = trimesh.remesh.subdivide(vertices, faces, return_index=True)
    parent = np.empty(len(fine_faces), dtype=np.int64)
    for face, children in index.items():
        parent[children] = face
    return fine_vertices, fine_faces, parent


def test_the_drape_finds_the_bands_faces_on_another_mesh_of_the_garment(trousers, tmp_path):
    t = trousers
    write_template_ply(tmp_path / "template.ply", t.vertices, t.faces)
    write_sewn_extras(tmp_path, t)
    expected = interfacing_scale(t.pattern)[t.sewn.garment.face_panel]
    assert np.count_nonzero(expected == INTERFACED_STRETCH_SCALE) == np.count_nonzero(_band_faces(t)) > 0
    assert np.array_equal(face_stretch_scale(tmp_path, t.vertices, t.faces), expected)
    vertices, faces, parent = _subdivided(t.vertices, t.faces)
    found = face_stretch_scale(tmp_path, vertices, faces)
    assert np.mean(found == expected[parent]) > 0.99  # a child's centroid lies inside its parent


def test_a_field_template_has_no_stiffer_faces(tmp_path):
    vertices = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    write_template_ply(tmp_path / "template.ply", vertices, np.array([[0, 1, 2]]))
    assert face_stretch_scale(tmp_path, vertices, np.array([[0, 1, 2]])) is None


def _band_stretch(t, draped_m: np.ndarray) -> float:
    """The band's 95th-percentile edge length over its length as sewn."""
    edges = mesh_edges(t.faces[_band_faces(t)])
    rest = np.linalg.norm(t.vertices[edges[:, 1]] - t.vertices[edges[:, 0]], axis=1)
    now = np.linalg.norm(draped_m[edges[:, 1]] - draped_m[edges[:, 0]], axis=1)
    return float(np.percentile(now / rest, 95))


@pytest.mark.slow
def test_the_interfaced_band_stretches_less_in_the_drape(trousers):
    t = trousers
    scale = interfacing_scale(t.pattern)[t.sewn.garment.face_panel]
    request, config = DrapeRequest(motion="rest", seconds=0.25), DrapeConfig(fps=12.0)
    plain = drape_garment(t.vertices, t.faces, request, config)
    interfaced = drape_garment(t.vertices, t.faces, request, config, face_stretch_scale=scale)
    assert interfaced.summary["interfaced_faces"] == np.count_nonzero(_band_faces(t))
    plain_stretch, band_stretch = _band_stretch(t, plain.rest_garment_m), _band_stretch(t, interfaced.rest_garment_m)
    print(f"band 95th-percentile stretch: plain {plain_stretch:.4f}, interfaced {band_stretch:.4f}")
    assert band_stretch - 1.0 < 0.5 * (plain_stretch - 1.0)


@pytest.mark.slow
def test_a_sewn_coat_whose_fit_does_not_converge_is_judged_and_walks():
    """The draft coat of seed 1: one vertex in a crease of the body is pulled back by its edges in every round of
    the fit's push-out, so the fit never converges, yet the fitted coat crosses nothing; the drape used to refuse it
    ('could not be fitted on the body'). It is judged as every frame is, and walks."""
    coat = sew_template(parse_prompt(KIND_EXAMPLES["coat"]), 1, get_preset("draft").template, load_body())
    result = drape_garment(coat.vertices, coat.faces, DrapeRequest(motion="walk", seconds=0.25), DrapeConfig())
    assert result.summary["max_garment_body_intersections"] == 0
    assert result.summary["max_garment_self_intersections"] == 0
    assert result.summary["fit_unconverged_vertices"] >= 0


BLAZER = "a black blazer with notched lapels"


@pytest.fixture(scope="module")
def blazer():
    return sew_template(parse_prompt(BLAZER), 0, get_preset("draft").template, load_body())


def _panel_faces(t, names: tuple[str, ...]) -> np.ndarray:
    return np.isin(t.sewn.garment.face_panel, [t.pattern.panel_index(n) for n in names])


def _lapel_lift_m(t, draped_m: np.ndarray) -> np.ndarray:
    """[lapel vertices] each lapel vertex's distance to the surface of the fronts it is turned back over."""
    import trimesh

    lapels = np.unique(t.faces[_panel_faces(t, ("lapel_l", "lapel_r"))])
    fronts = trimesh.Trimesh(draped_m, t.faces[_panel_faces(t, ("front_l", "front_r"))], process=False)
    return trimesh.proximity.closest_point(fronts, draped_m[lapels])[1]


def test_the_drape_finds_the_lapels_creases_on_another_mesh_of_the_garment(blazer, tmp_path):
    """template.panels.npz carries each face's bending multiple; the drape's mesh takes the smallest of the
    template faces under its centroid and corners: every creased template face stays creased on the template's own
    mesh and on a finer one, and only near the turned-back panels' seams. A file from before the key creases
    nothing."""
    t = blazer
    write_template_ply(tmp_path / "template.ply", t.vertices, t.faces)
    write_sewn_extras(tmp_path, t)
    own = template_bend_scale(t)
    creased = own < 1.0
    assert creased.any() and np.all(creased <= _panel_faces(t, ("lapel_l", "lapel_r", "collar")))
    found = face_bend_scale(tmp_path, t.vertices, t.faces)
    assert np.allclose(found[creased], own[creased])  # stored as float32
    # the faces gained lie on the other side of the fold (the fronts', the back's under the collar) or beside it
    near = np.isin(t.faces, t.faces[creased]).any(axis=1)
    assert np.all(near[found < 1.0]) and np.count_nonzero(found < 1.0) < 4 * np.count_nonzero(creased)
    vertices, faces, parent = _subdivided(t.vertices, t.faces)
    assert np.all(face_bend_scale(tmp_path, vertices, faces)[creased[parent]] < 1.0)
    with np.load(tmp_path / PANELS_NAME) as panels:
        older = {key: panels[key] for key in panels.files if key != FACE_BEND_KEY}
    np.savez(tmp_path / PANELS_NAME, **older)
    assert face_bend_scale(tmp_path, t.vertices, t.faces) is None
    assert face_stretch_scale(tmp_path, t.vertices, t.faces) is None  # a blazer has no interfaced panel


@pytest.mark.slow
def test_the_creased_lapels_stay_on_the_fronts_in_the_drape(blazer, tmp_path):
    """Without the creases the drape's flat rest bending springs the lapels open off the fronts (draft, seed 0, a
    0.25 s rest: lapel vertices 15.8-16.8 mm off at the median, 28-31 mm at most, against 4.5-5.2 and 11-13 mm as
    sewn); with the creases carried through template.panels.npz they stay at 7-8 and 17-19 mm."""
    t = blazer
    write_template_ply(tmp_path / "template.ply", t.vertices, t.faces)
    write_sewn_extras(tmp_path, t)
    request, config = DrapeRequest(motion="rest", seconds=0.25), DrapeConfig(fps=12.0)
    bend = face_bend_scale(tmp_path, t.vertices, t.faces)
    creased = drape_garment(t.vertices, t.faces, request, config, face_bend_scale=bend)
    plain = drape_garment(t.vertices, t.faces, request, config)
    assert creased.summary["creased_faces"] == np.count_nonzero(bend < 1.0) and plain.summary["creased_faces"] == 0
    assert creased.summary["max_garment_self_intersections"] == 0
    lift, plain_lift = _lapel_lift_m(t, creased.rest_garment_m), _lapel_lift_m(t, plain.rest_garment_m)
    print(f"lapel lift median / max: creased {np.median(lift) * 1000:.1f} / {lift.max() * 1000:.1f} mm, "
          f"plain {np.median(plain_lift) * 1000:.1f} / {plain_lift.max() * 1000:.1f} mm")
    assert np.median(lift) < 0.010 and lift.max() < 0.024
    assert np.median(plain_lift) > 0.012  # the check sees the lapels open without the creases
