import numpy as np
import pytest
import torch

from pipeline.deform.regularizers import face_normals, laplacian_loss, laplacian_matrix, normal_consistency_loss
from pipeline.deform.topology import build_topology

from .meshes import grid, tube


def _perturbed(verts: np.ndarray, seed: int = 0, scale: float = 0.02) -> torch.Tensor:
    rng = np.random.default_rng(seed)
    return torch.tensor(verts + rng.normal(0.0, scale, verts.shape), dtype=torch.float64, requires_grad=True)


def test_topology_of_tube_has_two_openings_and_all_interior_pairs():
    verts, faces = tube(n_around=12, n_rows=5)
    topo = build_topology(faces, len(verts))
    assert len(topo.boundary_loops) == 2
    assert sorted(len(loop) for loop in topo.boundary_loops) == [12, 12]
    assert int(topo.boundary_vertex.sum()) == 24
    # Euler for a tube: E = V + F (chi = 0); interior edges = E - boundary edges.
    assert len(topo.edges) == len(verts) + len(faces)
    assert len(topo.face_pairs) == len(topo.edges) - 24


def test_face_normals_of_flat_sheet_point_up_the_z_axis():
    verts, faces = grid()
    n = face_normals(torch.tensor(verts), torch.tensor(faces))
    torch.testing.assert_close(n, torch.tensor([[0.0, 0.0, 1.0]], dtype=n.dtype).expand_as(n))


def test_normal_consistency_is_zero_on_a_plane_and_positive_when_bent():
    verts, faces = grid()
    topo = build_topology(faces, len(verts))
    flat = torch.tensor(verts)
    assert float(normal_consistency_loss(flat, topo)) == pytest.approx(0.0, abs=1e-12)
    bent = flat.clone()
    bent[:, 2] = 0.3 * torch.sin(4.0 * bent[:, 0])
    assert float(normal_consistency_loss(bent, topo)) > 1e-4


def test_normal_consistency_from_the_start_keeps_the_starts_bends():
    """Measured from a folded start, the fold costs nothing and pulls nowhere; flattening it costs, as a new bend
    does (the flat form pulls the fold open)."""
    verts, faces = grid()
    topo = build_topology(faces, len(verts))
    folded = torch.tensor(verts)
    folded[:, 2] = 0.3 * torch.sin(4.0 * folded[:, 0])
    start = folded.clone()
    at_start = folded.clone().requires_grad_(True)
    loss = normal_consistency_loss(at_start, topo, start)
    loss.backward()
    assert float(loss) == pytest.approx(0.0, abs=1e-12)
    assert float(at_start.grad.abs().max()) < 1e-9
    flat_form = folded.clone().requires_grad_(True)
    normal_consistency_loss(flat_form, topo).backward()
    assert float(flat_form.grad.abs().max()) > 1e-4
    flattened = torch.tensor(verts)
    assert float(normal_consistency_loss(flattened, topo, start)) == pytest.approx(
        float(normal_consistency_loss(start, topo)), rel=1e-9)  # flattening costs what the fold costs from flat


def test_normal_consistency_from_the_start_gradient_matches_finite_differences():
    verts, faces = tube(n_around=8, n_rows=4)
    topo = build_topology(faces, len(verts))
    start = torch.tensor(verts, dtype=torch.float64)
    x = _perturbed(verts, seed=2)
    assert torch.autograd.gradcheck(lambda v: normal_consistency_loss(v, topo, start), (x,), eps=1e-6, atol=1e-6)


def test_normal_consistency_gradient_matches_finite_differences():
    verts, faces = tube(n_around=8, n_rows=4)
    topo = build_topology(faces, len(verts))
    x = _perturbed(verts)
    assert torch.autograd.gradcheck(lambda v: normal_consistency_loss(v, topo), (x,), eps=1e-6, atol=1e-6)


@pytest.mark.parametrize("kind", ["uniform", "cotangent"])
def test_laplacian_gradient_matches_finite_differences(kind):
    verts, faces = tube(n_around=8, n_rows=4)
    topo = build_topology(faces, len(verts))
    lap = laplacian_matrix(verts, topo, kind)
    x = _perturbed(verts, seed=1)
    assert torch.autograd.gradcheck(lambda v: laplacian_loss(v, lap), (x,), eps=1e-6, atol=1e-6)


@pytest.mark.parametrize("kind", ["uniform", "cotangent"])
def test_laplacian_vanishes_on_a_flat_regular_sheet_and_rows_sum_to_zero(kind):
    verts, faces = grid(n=7)
    topo = build_topology(faces, len(verts))
    lap = laplacian_matrix(verts, topo, kind)
    dense = lap.to_dense()
    torch.testing.assert_close(dense.sum(1), torch.zeros(len(verts), dtype=dense.dtype))
    interior = ~topo.boundary_vertex
    delta = dense @ torch.tensor(verts)
    # Straight boundary edges and a regular interior: zero Laplacian except at the four corners.
    corners = [0, 6, 42, 48]
    mask = torch.ones(len(verts), dtype=torch.bool)
    mask[corners] = False
    assert float(delta[mask].abs().max()) < 1e-9
    assert float(delta[interior].abs().max()) < 1e-9


def test_opening_vertices_average_only_along_their_loop():
    verts, faces = tube(n_around=10, n_rows=4)
    topo = build_topology(faces, len(verts))
    dense = laplacian_matrix(verts, topo, "uniform").to_dense()
    loop = topo.boundary_loops[0]
    for k, vertex in enumerate(loop):
        row = dense[vertex]
        neighbours = set(torch.nonzero(row).flatten().tolist()) - {int(vertex)}
        assert neighbours == {int(loop[k - 1]), int(loop[(k + 1) % len(loop)])}
    # So a round opening is not pulled towards the interior: its Laplacian is purely radial within its plane.
    delta = dense @ torch.tensor(verts)
    assert float(delta[torch.from_numpy(loop), 1].abs().max()) < 1e-12
