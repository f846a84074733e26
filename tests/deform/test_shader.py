import torch

from pipeline.deform.shader import NeuralShader, PositionalEncoding


def test_positional_encoding_holds_the_input_and_its_sinusoids():
    enc = PositionalEncoding(octaves=2)
    x = torch.tensor([[0.25, 0.0, 0.5]])
    out = enc(x)
    assert out.shape == (1, 3 + 12)
    torch.testing.assert_close(out[0, :3], x[0])
    # First octave (pi), x component: sin(pi * 0.25).
    torch.testing.assert_close(out[0, 3], torch.sin(torch.tensor(torch.pi * 0.25)))


def test_shader_fits_a_normal_dependent_shading_and_passes_gradients_to_normals():
    torch.manual_seed(0)
    shader = NeuralShader(hidden=64, layers=3, octaves=4)
    positions = torch.rand(256, 3) * 2 - 1
    normals = torch.nn.functional.normalize(torch.randn(256, 3), dim=-1).requires_grad_(True)
    view = torch.nn.functional.normalize(torch.randn(256, 3), dim=-1)
    light = torch.tensor([0.0, 0.0, 1.0])
    target = (0.2 + 0.6 * (normals.detach() @ light).clamp_min(0.0))[:, None].expand(-1, 3)
    opt = torch.optim.Adam(shader.parameters(), lr=5e-3)
    first = None
    for _ in range(150):
        opt.zero_grad()
        rgb = shader(positions, normals.detach(), view)
        loss = (rgb - target).abs().mean()
        first = float(loss) if first is None else first
        loss.backward()
        opt.step()
    assert float(loss) < 0.3 * first
    rgb = shader(positions, normals, view)
    assert float(rgb.min()) > 0.0 and float(rgb.max()) < 1.0
    rgb.sum().backward()
    assert float(normals.grad.abs().sum()) > 0.0
