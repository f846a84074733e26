"""Crossing counts on hand-made configurations; motions and pose options; option parsing with named fields."""

import numpy as np
import pytest

from pipeline.drape.checks import garment_body_crossings, garment_self_crossings
from pipeline.drape.motion import MOTIONS, motion_rotations, parse_pose
from pipeline.drape.stage import request_from_options
from pipeline.geometry.weld import weld
from pipeline.errors import InvalidInput
from tests.drape.garments import tube_faces

LABELS = ("root", "upperleg01.L", "upperleg01.R", "lowerleg01.L", "lowerleg01.R", "upperarm01.L", "upperarm01.R")


def square(y: float, size: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    h = size / 2
    return np.array([[-h, y, -h], [h, y, -h], [h, y, h], [-h, y, h]]), np.array([[0, 1, 2], [0, 2, 3]])


def test_an_edge_through_a_triangle_is_counted_and_a_clear_one_is_not():
    body, body_faces = square(0.0)
    # two garment edges pierce the square; its diagonal edge (x = z) passes clear of the garment triangle
    garment = np.array([[0.3, 0.2, 0.1], [0.4, 0.2, 0.1], [0.3, -0.2, 0.15]])
    assert garment_body_crossings(garment, np.array([[0, 1, 2]]), body, body_faces) == 2
    assert garment_body_crossings(garment + [0, 0.5, 0], np.array([[0, 1, 2]]), body, body_faces) == 0


def test_self_crossings_skip_neighbours_and_find_a_fold_through_the_sheet():
    tube = np.concatenate([np.stack([np.cos(a), np.full(8, y), np.sin(a)], 1) for y in (0.0, 0.1, 0.2)
                           for a in [np.linspace(0, 2 * np.pi, 8, endpoint=False)]])
    faces = tube_faces(8, 3)
    assert garment_self_crossings(tube, faces) == 0
    pierced = tube.copy()
    pierced[0] = [-1.5, 0.1, 0.0]  # vertex 0 pushed through the far side of the tube
    assert garment_self_crossings(pierced, faces) > 0


def test_every_motion_starts_at_rest_and_walk_swings_legs_in_opposition():
    for name in MOTIONS:
        rot = motion_rotations(name, LABELS, fps=10, seconds=1.0, pose={"upperarm01.L": [0, -30, 0]})
        assert rot.shape == (11, len(LABELS), 3) and np.abs(rot[0]).max() == 0.0
    walk = motion_rotations("walk", LABELS, fps=10, seconds=2.0)
    left, right = walk[:, 1, 0], walk[:, 2, 0]
    assert np.allclose(left, -right) and left.min() < -0.2 and left.max() > 0.2
    turn = motion_rotations("turn", LABELS, fps=10, seconds=2.0)
    assert turn[-1, 0, 2] == pytest.approx(np.pi / 2)
    pose = motion_rotations("pose", LABELS, fps=10, seconds=1.5, pose={"upperarm01.L": [0, -30, 0]})
    assert pose[-1, 5, 1] == pytest.approx(np.radians(-30))


@pytest.mark.parametrize(
    "options, field",
    [
        ({"motion": "dance"}, "motion"),
        ({"body": {"height": 2.0}}, "body.height"),
        ({"body": {"shoe_size": 0.5}}, "body"),
        ({"body": "not json"}, "body"),
        ({"tightness": "0.1"}, "tightness"),
        ({"seconds": "forever"}, "seconds"),
    ],
)
def test_bad_options_name_their_field(options, field):
    with pytest.raises(InvalidInput) as err:
        request_from_options(options)
    assert err.value.field == field


def test_pose_refuses_unknown_bones_and_bad_angles():
    with pytest.raises(InvalidInput) as err:
        parse_pose({"tail": [0, 0, 10]}, LABELS)
    assert err.value.field == "pose" and "tail" in err.value.message
    with pytest.raises(InvalidInput):
        parse_pose({"upperarm01.L": [0, 400, 0]}, LABELS)
    with pytest.raises(InvalidInput):
        motion_rotations("pose", LABELS, fps=10)


def test_string_options_from_the_command_line_parse():
    request, config = request_from_options({"drape": "true", "motion": "turn", "body": '{"height": 0.7}', "fps": "8"})
    assert request.motion == "turn" and request.shape.height == 0.7 and config.fps == 8.0


def test_weld_merges_seam_duplicates():
    vertices = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [1, 1, 0.0]])
    faces = np.array([[0, 1, 2], [3, 4, 2]])
    welded, welded_faces = weld(vertices, faces)
    assert len(welded) == 4 and np.allclose(welded[welded_faces], vertices[faces])
