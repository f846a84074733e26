"""The sewn garment as handed on is checked once more after the sewing's last moves: one connected piece with its
boundary, crossing itself nowhere (``pipeline.template.sewn.check_one_clean_piece``)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from pipeline.template.openings import TemplateError
from pipeline.template.sewn import check_one_clean_piece


def _open_tube(radius_m: float = 0.15, height_m: float = 0.4, y0_m: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """An open cylinder (two boundary loops), like a skirt."""
    tube = trimesh.creation.cylinder(radius=radius_m, height=height_m, sections=48)
    caps = np.abs(np.abs(tube.triangles_center[:, 2]) - height_m / 2) < 1e-9
    mesh = trimesh.Trimesh(tube.vertices, tube.faces[~caps], process=True)
    mesh.remove_unreferenced_vertices()
    mesh = mesh.subdivide().subdivide()
    vertices = np.asarray(mesh.vertices)[:, [0, 2, 1]] + np.array([0.0, y0_m, 0.0])
    return vertices, np.asarray(mesh.faces)[:, [0, 2, 1]]


def test_a_clean_open_tube_passes():
    vertices, faces = _open_tube()
    check_one_clean_piece("skirt", vertices, faces)


def test_a_garment_in_two_pieces_is_refused():
    a_v, a_f = _open_tube()
    b_v, b_f = _open_tube(y0_m=1.0)
    with pytest.raises(TemplateError, match="sewn skirt is not one connected piece"):
        check_one_clean_piece("skirt", np.vstack([a_v, b_v]), np.vstack([a_f, b_f + len(a_v)]))


def test_a_garment_that_crosses_itself_is_refused():
    vertices, faces = _open_tube()
    # push one side of the tube through the other, as a button pushed through the layer over it would
    near = vertices[:, 0] > 0.1
    folded = vertices.copy()
    folded[near, 0] -= 0.27
    with pytest.raises(TemplateError, match=r"sewn skirt crosses itself \(\d+ intersecting face pairs\)"):
        check_one_clean_piece("skirt", folded, faces)


def test_a_garment_its_decimated_collider_cannot_hold_is_sewn_again_on_the_finer_body(body):
    """The decimated collider smooths over the body's creases, so cloth settled against it can rest inside the full
    body where no lift brings it out without crossing its own layers (the undarted "a blue shirt dress", seed 2,
    on the 6000-triangle collider: "7 own face pairs crossing"; it fell back to the field template before the
    retry). Darted, that dress settles clean on 6000 triangles at seeds 0-6, so the case is made with a collider
    of 300 triangles: the first sew fails and the second, on ``retry_body_faces``, passes every check."""
    from pipeline.cloth.contact_check import cloth_crosses
    from pipeline.geometry import self_intersection_count
    from pipeline.geometry.quality import min_angle_deg
    from pipeline.parse.parser import read_prompt
    from pipeline.pattern.sewing import PatternSewConfig
    from pipeline.presets import get_preset
    from pipeline.template.sewn import sew_template

    spec = read_prompt("a blue shirt dress").spec
    sewn = sew_template(spec, 2, get_preset("draft").template, body, sew_config=PatternSewConfig(body_faces=300))
    assert sewn.metrics["sew_collider_faces"] == PatternSewConfig().retry_body_faces
    assert min_angle_deg(sewn.vertices, sewn.faces) >= 20.0
    assert self_intersection_count(sewn.vertices, sewn.faces) == 0
    assert not cloth_crosses(sewn.vertices, sewn.faces, body.vertices, body.faces)
    assert sorted(o.label for o in sewn.openings) == ["arm_l", "arm_r", "hem", "neck"]
