import numpy as np
import trimesh

from pipeline.deform.remesh import mean_edge_length, remesh_keep_openings, transfer_loop_labels
from pipeline.geometry import boundary_loops

from .meshes import tube


def _labelled_tube():
    verts, faces = tube(n_around=16, n_rows=6)
    loops = boundary_loops(faces)
    top = max(loops, key=lambda loop: verts[loop, 1].mean())
    bottom = min(loops, key=lambda loop: verts[loop, 1].mean())
    return verts, faces, {"waist": top, "hem": bottom}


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
    # The opening's perimeter survives (the loops are resampled along their old polylines).
    for label, loop in labels.items():
        ring = new_v[loop]
        perimeter = np.linalg.norm(ring - np.roll(ring, -1, axis=0), axis=1).sum()
        old_ring = verts[labelled[label]]
        old_perimeter = np.linalg.norm(old_ring - np.roll(old_ring, -1, axis=0), axis=1).sum()
        assert abs(perimeter - old_perimeter) < 0.02 * old_perimeter
    angles = np.degrees(trimesh.triangles.angles(mesh.triangles))
    assert angles.min() >= 15.0


def test_remesh_vertex_cap_coarsens_the_target_edge():
    from pipeline.deform.mesh_state import DeformMesh

    verts, faces, labelled = _labelled_tube()
    mesh = DeformMesh(verts, faces, labelled)
    capped = mesh.remeshed(0.5, max_vertices=len(verts))
    free = mesh.remeshed(0.5)
    assert len(capped.verts) < 0.6 * len(free.verts)
    assert 0.6 * len(verts) < len(capped.verts) < 1.6 * len(verts)
    assert set(capped.openings) == {"waist", "hem"}
