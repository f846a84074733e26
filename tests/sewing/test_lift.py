"""The lift off the body after the settle: where a coarse triangle still passes through a thin part of the body,
the larger clearance is applied round the crossing only, so a second layer elsewhere stays where it settled."""

import numpy as np
import pytest
import trimesh

from pipeline.body.distance import BodyDistanceQuery
from pipeline.cloth.contact_check import cloth_crosses
from pipeline.cloth.sew import SewingFailed
from pipeline.pattern.sewing import faces_through_body, lift_off_body


class _Solid:
    """A stand-in body: any closed mesh with the distance queries the lift uses."""

    def __init__(self, mesh: trimesh.Trimesh) -> None:
        self.vertices = np.asarray(mesh.vertices, dtype=np.float64)
        self.faces = np.asarray(mesh.faces, dtype=np.int64)
        self._query = BodyDistanceQuery(self.vertices, self.faces)

    def distance_query(self) -> BodyDistanceQuery:
        return self._query


def _scene():
    """A 9 mm rod (about a heel's radius) and a box 20 cm away; a band of three vertices a row round the rod, 2 mm off
    it (its chords pass through the rod once the vertices stand 5 mm off), and a patch 6 mm over the box's top."""
    rod = trimesh.creation.cylinder(radius=0.009, height=0.1, sections=48)
    box = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    box.apply_translation((0.2, 0.0, 0.0))
    solid = _Solid(trimesh.util.concatenate([rod, box]))
    angles = np.radians([90.0, 210.0, 330.0])
    ring = [(0.011 * np.cos(a), 0.011 * np.sin(a), z) for z in (0.0, 0.012) for a in angles]
    band_faces = [[k, (k + 1) % 3, 3 + k] for k in range(3)] + [[(k + 1) % 3, 3 + (k + 1) % 3, 3 + k] for k in range(3)]
    patch = [(0.17, -0.03, 0.056), (0.23, -0.03, 0.056), (0.23, 0.03, 0.056), (0.17, 0.03, 0.056)]
    vertices = np.array(ring + patch, dtype=np.float64)
    faces = np.array(band_faces + [[6, 7, 8], [6, 8, 9]], dtype=np.int64)
    return solid, vertices, faces


def test_the_faces_through_a_thin_part_are_found_and_lifted_there_only():
    solid, vertices, faces = _scene()
    clearance_m = 0.004
    # at the first clearance the band's chords cut the rod (the patch is already clear)
    from pipeline.template.fitting import push_outside

    first = push_outside(solid, vertices, clearance_m, rounds=8)
    crossing = faces_through_body(solid, first, faces, 0.05)
    assert len(crossing) >= 3 and np.all(crossing < 6), "the band's faces, not the patch's"
    lifted = lift_off_body(solid, vertices, faces, clearance_m)
    assert not cloth_crosses(lifted, faces, solid.vertices, solid.faces)
    # the band stands off the rod by the larger clearance; the patch, a layer that needed no lift, did not move
    assert np.all(solid.distance_query().signed_distance(lifted[:6]) > 1.5 * clearance_m)
    assert np.array_equal(lifted[6:], vertices[6:])


def test_a_crossing_between_an_edges_samples_is_found_and_lifted_there_only():
    """A 3 cm edge over a box's top edge, its ends 6 and 13.5 mm off the box, dips 0.16 mm into it only between
    a tenth and a tenth of the way along (t in 0.53-0.55): what a sleeve-hem edge over the wrist (hoodie seed 1)
    and a strap triangle over the shoulder (overalls seed 2) did. A search sampling each edge missed it, no local
    lift was tried, and the whole garment lifted twice as far crossed its own layers. A patch 6 mm over the top
    stands for a layer that needs no lift."""
    solid = _Solid(trimesh.creation.box(extents=(0.1, 0.1, 0.1)))
    length, off = 0.03, 0.006
    a = np.array([0.05 - 0.55 * length, 0.0, 0.05 + off])
    b = np.array([0.05 + 0.45 * length, 0.0, 0.05 + off - off / 0.53])
    patch = [(-0.03, -0.03, 0.056), (0.0, -0.03, 0.056), (0.0, 0.0, 0.056), (-0.03, 0.0, 0.056)]
    vertices = np.array([a, b, a + (0.0, 0.02, 0.0), *patch])
    faces = np.array([[0, 1, 2], [3, 4, 5], [3, 5, 6]])
    query = solid.distance_query()
    samples = a + np.linspace(0.0, 1.0, 11)[1:-1, None] * (b - a)
    assert query.signed_distance(samples).min() > 0.0 and query.signed_distance(vertices).min() >= 0.004
    assert cloth_crosses(vertices, faces, solid.vertices, solid.faces)
    assert faces_through_body(solid, vertices, faces, 0.05).tolist() == [0]
    lifted = lift_off_body(solid, vertices, faces, 0.004)
    assert not cloth_crosses(lifted, faces, solid.vertices, solid.faces)
    assert np.array_equal(lifted[3:], vertices[3:]), "the patch needed no lift and was not moved"


def test_a_lift_that_cannot_clear_says_whether_the_body_or_the_garments_own_layers_are_crossed():
    """Two triangles through each other far from the body: no lift clears them, and the failure says it is the
    garment's own layers (ipctk's test sees both; main's message named only the body)."""
    solid = _Solid(trimesh.creation.box(extents=(0.1, 0.1, 0.1)))
    vertices = np.array([(0.3, 0.0, 0.0), (0.34, 0.0, 0.0), (0.32, 0.04, 0.0),
                         (0.32, 0.02, -0.02), (0.32, 0.02, 0.02), (0.32, 0.06, 0.0)])
    faces = np.array([[0, 1, 2], [3, 4, 5]])
    with pytest.raises(SewingFailed, match=r"0 faces through the body, 1 own face pairs crossing"):
        lift_off_body(solid, vertices, faces, 0.004)
