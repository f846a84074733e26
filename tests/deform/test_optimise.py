import numpy as np
import torch

from pipeline.deform.mesh_state import DeformMesh
from pipeline.deform.optimise import SmoothedOffsets, VertexOffsets, _Solve
from pipeline.deform.regularizers import laplacian_loss

from .meshes import tube


def _mesh() -> DeformMesh:
    verts, faces = tube(n_around=16, n_rows=8, radius=0.25, height=0.6)
    return DeformMesh(verts, faces, {})


def _drive(params: VertexOffsets, grads: list[torch.Tensor], moving: torch.Tensor | None = None) -> np.ndarray:
    for grad in grads:
        params.positions().mul(grad).sum().backward()
        params.step(moving)
    return params.current_verts()


def test_smoothed_parametrisation_gradient_matches_finite_differences():
    params = SmoothedOffsets(_mesh(), 1e-2, 5.0)
    u = torch.randn(len(params.base), 3, dtype=torch.float64, requires_grad=True)
    assert torch.autograd.gradcheck(lambda x: _Solve.apply(x, params._solve), (u,), eps=1e-6, atol=1e-7)


def test_noisy_gradients_crumple_plain_adam_and_not_the_smoothed_steps():
    mesh = _mesh()
    gen = torch.Generator().manual_seed(0)
    noise = [torch.randn(len(mesh.verts), 3, generator=gen) for _ in range(40)]
    plain = _drive(VertexOffsets(mesh, 1e-3), noise)
    smooth = _drive(SmoothedOffsets(mesh, 1e-3, 10.0), noise)
    roughness = {name: float(laplacian_loss(torch.tensor(v - mesh.verts), mesh.laplacian))
                 for name, v in (("plain", plain), ("smooth", smooth))}
    assert roughness["smooth"] < 0.05 * roughness["plain"]


def test_smooth_motions_keep_their_speed_and_held_vertices_stay():
    mesh = _mesh()
    lift = [torch.tensor([0.0, -1.0, 0.0]).expand(len(mesh.verts), 3)] * 10  # descent lifts every vertex
    plain = _drive(VertexOffsets(mesh, 1e-3), lift)
    smooth = _drive(SmoothedOffsets(mesh, 1e-3, 10.0), lift)
    np.testing.assert_allclose(smooth[:, 1] - mesh.verts[:, 1], plain[:, 1] - mesh.verts[:, 1], rtol=1e-3)
    moving = torch.from_numpy(mesh.verts[:, 1] > 0.0)
    held = _drive(SmoothedOffsets(mesh, 1e-3, 10.0), lift, moving)
    np.testing.assert_allclose(held[~moving.numpy()], mesh.verts[~moving.numpy()], atol=1e-6)
    assert float((held[moving.numpy(), 1] - mesh.verts[moving.numpy(), 1]).min()) > 0.5 * 10 * 1e-3
