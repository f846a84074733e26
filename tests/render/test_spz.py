"""The .spz codec: round-trip errors within what each field's quantisation allows, and files assembled by hand from
the format's description decoded to the values the description gives."""

from __future__ import annotations

import gzip
import math
import struct

import numpy as np
import pytest
import torch

from pipeline.errors import InvalidInput
from pipeline.render.cameras import orbit_cameras
from pipeline.render.gaussians import render_gaussians
from pipeline.render.splat_ply import SplatCloud
from pipeline.render.spz import read_spz, write_spz

MAGIC = 0x5053474E
# The quantisation steps of the format's description, written out here rather than taken from the codec.
POSITION_STEP_M = 1 / 4096  # 12 fractional bits
OPACITY_STEP = 1 / 255
DC_STEP = 1 / (255 * 0.15)
LOG_SCALE_STEP = 1 / 16
SH1_STEP = 8 / 128  # 5 bits of the byte
SH_REST_STEP = 16 / 128  # 4 bits
ROTATION_STEP = math.sqrt(0.5) / 511  # a 9-bit magnitude of |q| / sqrt(2)


def _cloud(n: int, n_coeffs: int, seed: int = 0) -> SplatCloud:
    gen = torch.Generator().manual_seed(seed)
    return SplatCloud(
        means=(torch.rand(n, 3, generator=gen) - 0.5) * 1.8,
        quats=torch.randn(n, 4, generator=gen),
        scales=torch.exp(torch.rand(n, 3, generator=gen) * 6 - 9),  # 0.1 mm .. 5 cm
        opacities=torch.rand(n, generator=gen),
        # the SH bytes hold [-1, 1); the DC byte +/-3.3 (0.5 / 0.15)
        sh=torch.cat([torch.rand(n, 1, 3, generator=gen) * 6 - 3,
                      torch.rand(n, n_coeffs - 1, 3, generator=gen) * 1.8 - 0.9], dim=1),
    )


def _gunzipped(path) -> bytes:
    return gzip.decompress(path.read_bytes())


def test_written_header_and_sizes_follow_the_description(tmp_path):
    path = tmp_path / "g.spz"
    write_spz(path, _cloud(100, 9))
    raw = _gunzipped(path)
    magic, version, n, degree, fractional_bits, flags, reserved = struct.unpack("<IIIBBBB", raw[:16])
    assert raw[:4] == b"NGSP"
    assert (magic, version, n, degree, fractional_bits, flags, reserved) == (MAGIC, 3, 100, 2, 12, 1, 0)
    # positions 9, alpha 1, colour 3, scales 3, rotation 4, SH 8 coefficients x 3
    assert len(raw) == 16 + 100 * (9 + 1 + 3 + 3 + 4 + 24)


@pytest.mark.parametrize("n_coeffs", [1, 4, 16])
def test_round_trip_errors_stay_within_each_fields_quantisation(tmp_path, n_coeffs):
    cloud = _cloud(2000, n_coeffs)
    path = tmp_path / "g.spz"
    write_spz(path, cloud)
    back = read_spz(path)
    assert len(back) == 2000 and back.sh.shape == (2000, n_coeffs, 3)
    f32 = 1e-6
    position_err = (back.means - cloud.means).abs().max().item()
    assert position_err <= POSITION_STEP_M / 2 + f32
    assert (back.opacities - cloud.opacities).abs().max().item() <= OPACITY_STEP / 2 + f32
    assert (back.sh[:, 0] - cloud.sh[:, 0]).abs().max().item() <= DC_STEP / 2 + f32
    assert (back.scales.log() - cloud.scales.log()).abs().max().item() <= LOG_SCALE_STEP / 2 + 1e-5
    if n_coeffs > 1:
        sh1_err = (back.sh[:, 1:4] - cloud.sh[:, 1:4]).abs().max().item()
        # rounding to 1/128, then to the 5-bit bucket
        assert sh1_err <= SH1_STEP / 2 + 0.5 / 128 + f32
    if n_coeffs > 4:
        assert (back.sh[:, 4:] - cloud.sh[:, 4:]).abs().max().item() <= SH_REST_STEP / 2 + 0.5 / 128 + f32
    # The quantisation is real: 2000 random values reach most of each half step.
    assert position_err > 0.4 * POSITION_STEP_M

    # Rotations: the three stored components within half a step; the rebuilt largest one (>= 1/2) within what
    # those errors allow through w = sqrt(1 - sum q_i^2). Compared up to the sign (q and -q are one rotation).
    q = (cloud.quats / cloud.quats.norm(dim=1, keepdim=True)).double()
    r = back.quats.double()
    r = r * torch.sign((q * r).sum(dim=1, keepdim=True))
    largest = q.abs().argmax(dim=1)
    err = (r - q).abs()
    stored = torch.ones_like(err, dtype=torch.bool)
    stored[torch.arange(len(q)), largest] = False
    delta = ROTATION_STEP / 2
    assert err[stored].max().item() <= delta + f32
    small_sum = (q.abs() * stored).sum(dim=1)
    rebuilt_bound = (2 * small_sum * delta + 3 * delta ** 2) / q.abs().max(dim=1).values
    assert (err[~stored] <= rebuilt_bound + f32).all()


def test_round_trip_renders_nearly_the_same_image(tmp_path):
    gen = torch.Generator().manual_seed(3)
    n = 400
    cloud = SplatCloud(means=(torch.rand(n, 3, generator=gen) - 0.5) * 0.6, quats=torch.randn(n, 4, generator=gen),
                       scales=torch.rand(n, 3, generator=gen) * 0.03 + 0.01,
                       opacities=torch.rand(n, generator=gen) * 0.8 + 0.1,
                       sh=torch.randn(n, 1, 3, generator=gen) * 0.8)
    write_spz(tmp_path / "g.spz", cloud)
    back = read_spz(tmp_path / "g.spz")
    cams = orbit_cameras([0.0, 30.0], [0.0, 120.0], 1.6, 45.0, 48)
    before = render_gaussians(cloud.means, cloud.quats, cloud.scales, cloud.opacities, cloud.sh, cams)["rgb"]
    after = render_gaussians(back.means, back.quats, back.scales, back.opacities, back.sh, cams)["rgb"]
    assert (after - before).abs().mean().item() < 0.01
    assert (after - before).abs().max().item() < 0.1


def _v3_file(points: list[dict], degree: int = 0, fractional_bits: int = 12, version: int = 3) -> bytes:
    """An spz file put together field by field from the format's description (not by the codec)."""
    header = struct.pack("<IIIBBBB", MAGIC, version, len(points), degree, fractional_bits, 0, 0)
    body = b""
    for key in ("position", "alpha", "colour", "scale", "rotation", "sh"):
        body += b"".join(bytes(p[key]) for p in points)
    return gzip.compress(header + body)


def test_decodes_a_version_3_file_assembled_by_hand(tmp_path):
    points = [
        {  # x = +1 m, y = -1 m, z = 0.5 m at 12 fractional bits: 4096, -4096 (0xFFF000), 2048
         "position": [0x00, 0x10, 0x00, 0x00, 0xF0, 0xFF, 0x00, 0x08, 0x00],
         "alpha": [255], "colour": [255, 128, 0], "scale": [160, 144, 112],
         # identity: w (index 3) is the largest and dropped, the others zero
         "rotation": [0x00, 0x00, 0x00, 0xC0],
         # SH degree 1: (b - 128) / 128
         "sh": [128, 192, 64, 128, 128, 128, 255, 0, 136]},
        {  # x = -0.25 m (-1024 = 0xFFFC00), y = 2^-12 m, z = 0
         "position": [0x00, 0xFC, 0xFF, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00],
         "alpha": [51], "colour": [128, 128, 128], "scale": [0, 255, 160],
         # 90 deg about x: x (index 0) largest, dropped; stored y, z, w at bits 20, 10, 0: w = 511 (1 / sqrt 2)
         "rotation": [0xFF, 0x01, 0x00, 0x00],
         "sh": [128] * 9},
    ]
    path = tmp_path / "hand.spz"
    path.write_bytes(_v3_file(points, degree=1))
    cloud = read_spz(path)
    assert len(cloud) == 2
    np.testing.assert_allclose(cloud.means.numpy(), [[1.0, -1.0, 0.5], [-0.25, 1 / 4096, 0.0]], atol=1e-7)
    np.testing.assert_allclose(cloud.opacities.numpy(), [1.0, 0.2], atol=1e-7)
    np.testing.assert_allclose(cloud.sh[:, 0].numpy(),
                               [[0.5 / 0.15, (128 / 255 - 0.5) / 0.15, -0.5 / 0.15], [(128 / 255 - 0.5) / 0.15] * 3],
                               atol=1e-5)
    np.testing.assert_allclose(cloud.scales.numpy(), [[1.0, math.exp(-1), math.exp(-3)],
                                                      [math.exp(-10), math.exp(255 / 16 - 10), 1.0]], rtol=1e-5)
    s = math.sqrt(0.5)
    np.testing.assert_allclose(cloud.quats.numpy(), [[1, 0, 0, 0], [s, s, 0, 0]], atol=1e-6)  # w x y z
    np.testing.assert_allclose(cloud.sh[0, 1:].numpy(), [[0, 0.5, -0.5], [0, 0, 0], [127 / 128, -1, 0.0625]],
                               atol=1e-7)
    np.testing.assert_allclose(cloud.sh[1, 1:].numpy(), np.zeros((3, 3)), atol=1e-7)


def test_decodes_a_negative_smallest_three_component(tmp_path):
    # A 90 deg turn about -y as w = 1/sqrt2, y = -1/sqrt2: w (index 3) dropped; x at bits 20-29 = 0, y at bits
    # 10-19 = sign bit + 511, z at bits 0-9 = 0.
    word = (3 << 30) | ((0x200 | 511) << 10)
    point = {"position": [0] * 9, "alpha": [128], "colour": [128] * 3, "scale": [100] * 3,
             "rotation": list(struct.pack("<I", word)), "sh": []}
    path = tmp_path / "turn.spz"
    path.write_bytes(_v3_file([point]))
    s = math.sqrt(0.5)
    np.testing.assert_allclose(read_spz(path).quats.numpy(), [[s, 0, -s, 0]], atol=1e-6)


def test_decodes_version_2_rotations_and_version_1_half_float_positions(tmp_path):
    # v2: x y z as b / 127.5 - 1, w rebuilt: bytes (255, 127.5 ~ 128, 0)
    v2 = {"position": [0x00, 0x08, 0x00] + [0] * 6, "alpha": [0], "colour": [0] * 3, "scale": [0] * 3,
          "rotation": [191, 128, 64], "sh": []}
    path = tmp_path / "v2.spz"
    path.write_bytes(_v3_file([v2], version=2))
    cloud = read_spz(path)
    x, y, z = 191 / 127.5 - 1, 128 / 127.5 - 1, 64 / 127.5 - 1
    np.testing.assert_allclose(cloud.quats.numpy(), [[math.sqrt(1 - x * x - y * y - z * z), x, y, z]], atol=1e-6)
    np.testing.assert_allclose(cloud.means.numpy(), [[0.5, 0, 0]], atol=1e-7)
    # v1: positions as three float16 (1.5 = 0x3E00, -2 = 0xC000, 0.25 = 0x3400), rotations as v2
    v1 = dict(v2, position=list(struct.pack("<HHH", 0x3E00, 0xC000, 0x3400)))
    path = tmp_path / "v1.spz"
    path.write_bytes(_v3_file([v1], version=1))
    np.testing.assert_allclose(read_spz(path).means.numpy(), [[1.5, -2.0, 0.25]])


@pytest.mark.parametrize(("content", "message"), [
    (b"ply\nformat ascii 1.0\n", "not a readable gzip stream"),
    (gzip.compress(b"NOTSPZ" + bytes(10)), "not an spz file"),
    (gzip.compress(struct.pack("<IIIBBBB", MAGIC, 4, 1, 0, 12, 0, 0) + bytes(32)), "spz version 4 is not supported"),
    (gzip.compress(struct.pack("<IIIBBBB", MAGIC, 3, 10, 0, 12, 0, 0) + bytes(20)), "truncated: 10 Gaussians"),
    (gzip.compress(struct.pack("<IIIBBBB", MAGIC, 3, 1, 4, 12, 0, 0) + bytes(20)), "SH degree 4"),
    (gzip.compress(struct.pack("<IIIBBBB", MAGIC, 3, 2**31, 0, 12, 0, 0)), "more than the"),
    (gzip.compress(b"NGSP"), "16-byte spz header"),
], ids=["ply", "magic", "version-4", "truncated", "sh-degree", "too-many", "short-header"])
def test_bad_files_are_refused_naming_the_file(tmp_path, content, message):
    path = tmp_path / "capture.spz"
    path.write_bytes(content)
    with pytest.raises(InvalidInput, match=message) as info:
        read_spz(path)
    assert info.value.field == "capture.spz"
    assert "capture.spz" in info.value.message


def test_writer_refuses_what_the_format_cannot_hold(tmp_path):
    far = _cloud(3, 1)
    far = SplatCloud(far.means + torch.tensor([3000.0, 0, 0]), far.quats, far.scales, far.opacities, far.sh)
    with pytest.raises(InvalidInput, match=r"beyond the \+/-2048 m") as info:
        write_spz(tmp_path / "far.spz", far)
    assert info.value.field == "means"
    bad = _cloud(3, 1)
    with pytest.raises(InvalidInput, match="sh: expected") as info:
        write_spz(tmp_path / "sh.spz", SplatCloud(bad.means, bad.quats, bad.scales, bad.opacities, bad.sh[:, :, :2]))
    nan = bad.opacities.clone()
    nan[1] = float("nan")
    with pytest.raises(InvalidInput, match="opacities: expected finite") as info:
        write_spz(tmp_path / "nan.spz", SplatCloud(bad.means, bad.quats, bad.scales, nan, bad.sh))
    assert not (tmp_path / "far.spz").exists()
