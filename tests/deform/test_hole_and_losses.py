import torch

from pipeline.deform.hole import facing_away_score, hole_loss, hole_mask
from pipeline.deform.losses import mask_loss, normal_loss, rgb_l1_loss, sample_pixels


def _one_pixel(normal, position, center):
    return (
        torch.tensor(normal, dtype=torch.float64).view(1, 1, 1, 3),
        torch.tensor(position, dtype=torch.float64).view(1, 1, 1, 3),
        torch.tensor(center, dtype=torch.float64).view(1, 1, 1, 3),
    )


def test_facing_away_score_is_positive_only_for_surfaces_turned_from_the_camera():
    camera = (0.0, 0.0, 3.0)
    towards = facing_away_score(*_one_pixel((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), camera))
    away = facing_away_score(*_one_pixel((0.0, 0.0, -1.0), (0.0, 0.0, 0.0), camera))
    assert float(towards) == -1.0
    assert float(away) == 1.0


def test_hole_mask_is_binary_forward_and_straight_through_backward():
    score = torch.tensor([[[-0.4, 0.2], [0.7, -0.1]]], dtype=torch.float64, requires_grad=True)
    coverage = torch.tensor([[[1.0, 1.0], [0.0, 1.0]]], dtype=torch.float64)
    mask = hole_mask(score, coverage)
    assert mask.tolist() == [[[0.0, 1.0], [0.0, 0.0]]]
    reference = torch.tensor([[[1.0, 1.0], [0.0, 0.0]]], dtype=torch.float64)
    hole_loss(mask, reference).backward()
    # d/d score of mean((M - R)^2) with dM/dscore := 1 on covered pixels, 0 on background.
    expected = 2.0 * (mask.detach() - reference) / 4.0 * coverage
    torch.testing.assert_close(score.grad, expected)
    # The pixel that should face away but does not gets pushed towards a positive score.
    assert float(score.grad[0, 0, 0]) < 0.0


def test_hole_gradient_turns_a_normal_to_face_away():
    normal = torch.tensor([[[[0.0, 0.6, 0.8]]]], dtype=torch.float64, requires_grad=True)
    position = torch.zeros(1, 1, 1, 3, dtype=torch.float64)
    center = torch.tensor([0.0, 0.0, 3.0], dtype=torch.float64)
    mask = hole_mask(facing_away_score(normal, position, center), torch.ones(1, 1, 1, dtype=torch.float64))
    hole_loss(mask, torch.ones(1, 1, 1, dtype=torch.float64)).backward()
    # Descent direction -grad has a negative z: the normal rotates away from the camera at +z.
    assert float(-normal.grad[0, 0, 0, 2]) < 0.0


def test_mask_loss_is_mse():
    a = torch.tensor([[[0.0, 1.0, 0.5]]])
    b = torch.tensor([[[1.0, 1.0, 0.0]]])
    assert abs(float(mask_loss(a, b)) - (1.0 + 0.0 + 0.25) / 3.0) < 1e-7


def test_sample_pixels_keeps_about_the_fraction_and_only_valid_pixels():
    valid = torch.zeros(4, 64, 64, dtype=torch.bool)
    valid[:, :32] = True
    picked = sample_pixels(valid, 0.75, torch.Generator().manual_seed(0))
    assert not bool((picked & ~valid).any())
    share = float(picked.sum()) / float(valid.sum())
    assert 0.72 < share < 0.78


def test_rgb_l1_is_the_mean_absolute_colour_error_and_zero_without_pixels():
    rendered = torch.zeros(2, 3)
    target = torch.tensor([[0.5, 0.5, 0.5], [1.0, 0.0, 1.0]])
    assert abs(float(rgb_l1_loss(rendered, target)) - (1.5 + 2.0) / 6.0) < 1e-7
    assert float(rgb_l1_loss(torch.zeros(0, 3), torch.zeros(0, 3))) == 0.0


def test_normal_loss_weights_frontal_pixels_and_skips_grazing_ones():
    view = torch.tensor([0.0, 0.0, -1.0]).expand(1, 1, 3, 3)
    target = torch.tensor([[[[0.0, 0.0, 1.0], [0.0, 0.995, 0.0998], [0.0, 0.0, 1.0]]]])
    target = target / target.norm(dim=-1, keepdim=True)
    rendered = torch.tensor([[[[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]]])
    pixels = torch.ones(1, 1, 3, dtype=torch.bool)
    loss = normal_loss(rendered, target, view, pixels, facing_eps=-0.1)
    # Pixel 1 is grazing (n.d = -0.0998 > -0.1) and skipped; pixels 0 and 2 both weigh e^1: (1 + 0) / 2.
    assert abs(float(loss) - 0.5) < 1e-6


def test_antialiased_fine_renders_give_finite_losses_and_move_the_mesh():
    from dataclasses import replace

    import numpy as np

    from pipeline.deform.fine import run_fine
    from pipeline.deform.frame import UnitFrame
    from pipeline.deform.known_garment import detailed_garment, render_guidance
    from pipeline.deform.mesh_state import DeformMesh
    from pipeline.geometry import boundary_loops
    from pipeline.presets import DeformConfig
    from pipeline.render.cameras import paper_views

    from .meshes import tube

    verts, faces = tube(n_around=16, n_rows=6, radius=0.25, height=0.6)
    known_v, known_f = detailed_garment(verts, faces)
    guidance = render_guidance(known_v, known_f, paper_views(2.0, 30.0, 32))
    loops = boundary_loops(faces)
    frame = UnitFrame.fit(verts)
    mesh = DeformMesh(frame.to_unit(verts), faces, {"a": loops[0], "b": loops[1]})
    config = replace(DeformConfig(), antialias_renders=True, fine_iterations=3, fine_views_per_step=4,
                     shader_hidden=16)
    out, log = run_fine(mesh, frame, guidance, config, torch.Generator().manual_seed(0))
    assert all(np.isfinite(list(step.values())).all() for step in log)
    assert {"shading", "normal", "hole", "mask"} <= set(log[0])
    assert float(np.abs(out.verts - mesh.verts).max()) > 1e-4
