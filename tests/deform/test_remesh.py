import numpy as np
import trimesh

from pipeline.deform.remesh import mean_edge_length, remesh_keep_openings, split_boundary_edges, transfer_loop_labels
from pipeline.deform.topology import boundary_loops_of, build_topology

from .meshes import tube


def _labelled_tube():
    verts, faces = tube(n_around=16, n_rows=6)
    loops = boundary_loops_of(faces)
    top = max(loops, key=lambda loop: verts[loop, 1].mean())
    bottom = min(loops, key=lambda loop: verts[loop, 1].mean())
    return verts, faces, {"waist": top, "hem": bottom}


def test_split_boundary_edges_halves_the_openings_and_keeps_the_surface_manifold():
    verts, faces, _ = _labelled_tube()
    old_len = np.linalg.norm(verts[0] - verts[1])
    new_v, new_f = split_boundary_edges(verts, faces, 0.75 * old_len)
    loops = boundary_loops_of(new_f)
    assert sorted(len(loop) for loop in loops) == [32, 32]
    np.testing.assert_array_equal(new_v[: len(verts)], verts)
    mesh = trimesh.Trimesh(new_v, new_f, process=False)
    assert mesh.body_count == 1
    build_topology(new_f, len(new_v))  # raises when an edge has more than two faces
    assert abs(mesh.area - trimesh.Trimesh(verts, faces, process=False).area) < 1e-9


def test_remesh_halves_edges_keeps_openings_and_their_labels():
    verts, faces, labelled = _labelled_tube()
    target = mean_edge_length(verts, faces) / 2
    new_v, new_f = remesh_keep_openings(verts, faces, target)
    assert abs(mean_edge_length(new_v, new_f) - target) < 0.25 * target
    mesh = trimesh.Trimesh(new_v, new_f, process=False)
    assert mesh.body_count == 1 and not mesh.is_watertight
    labels = transfer_loop_labels(verts, labelled, new_v, new_f)
    assert set(labels) == {"waist", "hem"}
    assert new_v[labels["waist"], 1].min() > 0.29 and new_v[labels["hem"], 1].max() < -0.29
    # The opening's perimeter survives (midpoints lie on the old polyline).
    for label, loop in labels.items():
        ring = new_v[loop]
        perimeter = np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1).sum()
        old_ring = verts[labelled[label]]
        old_perimeter = np.linalg.norm(old_ring - np.roll(old_ring, -1, axis=0), axis=1).sum()
        assert abs(perimeter - old_perimeter) < 1e-9
    angles = np.degrees(trimesh.triangles.angles(mesh.triangles))
    assert angles.min() >= 15.0
