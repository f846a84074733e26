import numpy as np
import pytest
import torch

from pipeline.errors import InvalidInput
from pipeline.render.cameras import orbit_cameras
from pipeline.render.gaussians import render_gaussians
from pipeline.render.splat_ply import SplatCloud, read_splat_ply, write_splat_ply


def _cloud(n: int = 50, n_coeffs: int = 4) -> SplatCloud:
    gen = torch.Generator().manual_seed(0)
    return SplatCloud(
        means=torch.rand(n, 3, generator=gen) - 0.5,
        quats=torch.randn(n, 4, generator=gen),
        scales=torch.rand(n, 3, generator=gen) * 0.05 + 0.01,
        opacities=torch.rand(n, generator=gen) * 0.9 + 0.05,
        sh=torch.randn(n, n_coeffs, 3, generator=gen) * 0.5,
    )


def test_header_and_bytes_follow_the_3dgs_layout(tmp_path):
    cloud = _cloud(7, 4)
    path = tmp_path / "gaussians.ply"
    write_splat_ply(path, cloud)
    raw = path.read_bytes()
    header, _, body = raw.partition(b"end_header\n")
    lines = header.decode("ascii").splitlines()
    assert lines[:3] == ["ply", "format binary_little_endian 1.0", "element vertex 7"]
    names = [line.split()[-1] for line in lines if line.startswith("property")]
    assert names == (["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"]
                     + [f"f_rest_{i}" for i in range(9)]
                     + ["opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"])
    assert all(line.startswith("property float ") for line in lines if line.startswith("property"))
    values = np.frombuffer(body, dtype="<f4").reshape(7, len(names))
    assert np.allclose(values[:, 0:3], cloud.means.numpy())
    assert np.allclose(values[:, 6:9], cloud.sh[:, 0].numpy())
    # f_rest is channel-major: the three red coefficients first.
    assert np.allclose(values[:, 9:12], cloud.sh[:, 1:, 0].numpy())
    assert np.allclose(values[:, 18], np.log(cloud.opacities.numpy() / (1 - cloud.opacities.numpy())), atol=1e-5)
    assert np.allclose(values[:, 19:22], np.log(cloud.scales.numpy()), atol=1e-6)
    assert np.allclose(values[:, 22:26], cloud.quats.numpy())


@pytest.mark.parametrize("n_coeffs", [1, 16])
def test_round_trip_renders_the_same_image(tmp_path, n_coeffs):
    cloud = _cloud(80, n_coeffs)
    path = tmp_path / "g.ply"
    write_splat_ply(path, cloud)
    loaded = read_splat_ply(path)
    for name in ("means", "quats", "scales", "opacities", "sh"):
        assert torch.allclose(getattr(loaded, name), getattr(cloud, name), rtol=1e-5, atol=1e-6), name
    cams = orbit_cameras([0.0, 30.0], [0.0, 90.0], 2.0, 45.0, 24)
    before = render_gaussians(cloud.means, cloud.quats, cloud.scales, cloud.opacities, cloud.sh, cams)
    after = render_gaussians(loaded.means, loaded.quats, loaded.scales, loaded.opacities, loaded.sh, cams)
    assert torch.allclose(before["rgb"], after["rgb"], atol=1e-4)


def test_reads_ascii_doubles_in_another_order(tmp_path):
    names = ["rot_0", "rot_1", "rot_2", "rot_3", "x", "y", "z", "opacity", "scale_0", "scale_1", "scale_2",
             "f_dc_0", "f_dc_1", "f_dc_2"]
    header = ["ply", "format ascii 1.0", "element vertex 2"] + [f"property double {n}" for n in names] + ["end_header"]
    rows = ["1 0 0 0 0.1 0.2 0.3 0 -3 -3 -3 1 2 3", "0 1 0 0 -0.1 -0.2 -0.3 2 -2 -2 -2 0 0 0"]
    path = tmp_path / "other.ply"
    path.write_text("\n".join(header + rows) + "\n")
    cloud = read_splat_ply(path)
    assert cloud.means[0].tolist() == pytest.approx([0.1, 0.2, 0.3])
    assert cloud.opacities.tolist() == pytest.approx([0.5, 1 / (1 + np.exp(-2))], rel=1e-6)
    assert cloud.scales[1].tolist() == pytest.approx([np.exp(-2)] * 3, rel=1e-6)
    assert cloud.sh.shape == (2, 1, 3) and cloud.sh[0, 0].tolist() == pytest.approx([1, 2, 3])


def test_missing_properties_are_named(tmp_path):
    path = tmp_path / "points.ply"
    path.write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                    "property float z\nend_header\n0 0 0\n")
    with pytest.raises(InvalidInput) as err:
        read_splat_ply(path)
    assert err.value.field == "gaussians.ply" and "opacity" in err.value.message
    (tmp_path / "junk.ply").write_bytes(b"not a ply")
    with pytest.raises(InvalidInput):
        read_splat_ply(tmp_path / "junk.ply")
