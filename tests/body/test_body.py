import numpy as np
import pytest

from pipeline.body import BodyShape, load_body, signed_distance_to_body
from pipeline.body import model as body_model
from pipeline.body.cache import cache_dir
from pipeline.errors import InvalidInput


def test_frame_feet_on_floor_facing_plus_z_left_on_plus_x(body):
    v = body.vertices
    assert v[:, 1].min() == pytest.approx(0.0, abs=1e-9)
    assert 1.45 < v[:, 1].max() < 1.95
    feet = v[v[:, 1] < 0.04]
    # toes point forward: the feet reach further along +Z than the heels do along -Z
    assert feet[:, 2].max() > 1.5 * abs(feet[:, 2].min())
    assert body.landmarks["shoulder_l"][0] > 0.1 and body.landmarks["shoulder_r"][0] < -0.1
    assert body.landmarks["hip_l"][0] > 0.0 and body.landmarks["ankle_l"][0] > 0.0


def test_a_pose_arms_down_about_45_deg_with_straight_elbows(body):
    lm = body.landmarks
    for side in "lr":
        upper = lm[f"elbow_{side}"] - lm[f"shoulder_{side}"]
        fore = lm[f"wrist_{side}"] - lm[f"elbow_{side}"]
        below_horizontal = np.degrees(np.arctan2(-upper[1], np.hypot(upper[0], upper[2])))
        assert 35 < below_horizontal < 60
        bend = np.degrees(np.arccos(np.dot(upper, fore) / np.linalg.norm(upper) / np.linalg.norm(fore)))
        assert bend < 3.0
    # the arms clear the torso below the armpits: a section at chest height has three pieces
    from pipeline.body.sections import section_components

    assert len(section_components(body.vertices, body.faces, body.measurements.heights_m["chest"])) == 3


def test_measurements_are_plausible_and_ordered(body):
    m = body.measurements
    h = m.heights_m
    assert 0.28 < m.neck_girth_m < 0.45
    assert 0.75 < m.chest_girth_m < 1.2 and 0.6 < m.waist_girth_m < 1.1 and 0.8 < m.hip_girth_m < 1.25
    assert m.waist_girth_m < m.chest_girth_m and m.waist_girth_m < m.hip_girth_m
    assert 0.33 < m.shoulder_width_m < 0.55
    assert 0.4 < m.arm_length_m < 0.7
    assert 0.6 < m.inseam_m < 0.95
    order = ["ankle", "knee", "crotch", "hip", "waist", "chest", "armpit", "shoulder", "neck_base"]
    assert [h[k] for k in order] == sorted(h[k] for k in order)
    assert m.height_m > h["neck_base"] + 0.15


def test_signed_distance_along_normals(body):
    import trimesh

    mesh = trimesh.Trimesh(body.vertices, body.faces, process=False)
    rng = np.random.default_rng(0)
    # skin of the torso and legs: away from the hands, toes and the closed eyes / mouth parts inside the head
    centers_all = mesh.triangles_center
    skin = (np.abs(centers_all[:, 0]) < 0.3) & (centers_all[:, 1] > 0.15) & (centers_all[:, 1] < 1.35)
    faces = rng.choice(np.flatnonzero(skin), 2000, replace=False)
    centers = centers_all[faces]
    normals = mesh.face_normals[faces]
    offset_m = 0.002
    outside = signed_distance_to_body(body, centers + offset_m * normals)
    inside = signed_distance_to_body(body, centers - offset_m * normals)
    # a 2 mm step along the face normal lands (almost always) 2 mm away, on the expected side
    assert np.median(outside) == pytest.approx(offset_m, abs=2e-4)
    assert np.median(inside) == pytest.approx(-offset_m, abs=2e-4)
    assert (outside > 0).mean() > 0.995 and (inside < 0).mean() > 0.995
    far = signed_distance_to_body(body, np.array([[0.0, 0.9, 2.0]]))
    assert far[0] > 1.7


def test_distance_grid_matches_exact_queries_near_the_surface(body):
    grid = body.distance_grid()
    rng = np.random.default_rng(1)
    idx = rng.choice(len(body.vertices), 3000, replace=False)
    points = body.vertices[idx] + rng.normal(scale=0.03, size=(3000, 3))
    exact = signed_distance_to_body(body, points)
    approx = grid.sample(points)
    err = np.abs(exact - approx)
    assert np.percentile(err, 95) < 0.002 and err.max() < 0.012


def test_signed_distance_refuses_bad_shape(body):
    with pytest.raises(InvalidInput) as err:
        signed_distance_to_body(body, np.zeros((4, 2)))
    assert err.value.field == "points"


def test_cache_round_trip_gives_identical_body(body):
    assert (cache_dir() / f"body-{body.cache_key}.npz").is_file()
    body_model._MEMORY.clear()
    again = load_body()
    assert again is not body
    np.testing.assert_array_equal(again.vertices, body.vertices)
    np.testing.assert_array_equal(again.faces, body.faces)
    assert again.measurements == body.measurements
    assert set(again.landmarks) == set(body.landmarks)


def test_shape_changes_the_body(body):
    tall = load_body(BodyShape(height=0.9))
    assert tall.measurements.height_m > body.measurements.height_m + 0.05
    assert tall.cache_key != body.cache_key


@pytest.mark.parametrize("bad", [{"height": 1.5}, {"weight": -0.1}, {"age": "old"}, {"gender": True}])
def test_shape_refuses_out_of_range(bad):
    with pytest.raises(InvalidInput) as err:
        BodyShape(**bad)
    assert err.value.field == f"body.{next(iter(bad))}"


def test_shape_from_dict_refuses_unknown_keys():
    with pytest.raises(InvalidInput, match="unknown parameter"):
        BodyShape.from_dict({"heigth": 0.5})
