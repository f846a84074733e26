"""Gaussians <-> Niantic's compressed ``.spz`` (versions 1-3 read, version 3 written): 20 bytes a Gaussian before
gzip at SH degree 0 (the PLY's 68), a fifth of the PLY on disk (a draft t-shirt's 42k Gaussians: 2.86 MB -> 0.58 MB).

Written from the format's public description (the nianticlabs/spz README and the v3 specification). A file is
one gzip stream: a 16-byte little-endian header, then each attribute for every Gaussian in turn:

===========  ====================  ===========================================================================
array        bytes per Gaussian    encoding (decoded value from the stored integer ``b``)
===========  ====================  ===========================================================================
positions    9 (v1: 6)             x y z as signed 24-bit fixed point: ``b / 2**fractional_bits`` metres
                                   (v1: three float16)
alphas       1                     opacity ``b / 255`` (the activated value, not the logit)
colours      3                     SH degree-0 coefficient ``(b / 255 - 0.5) / 0.15`` (0.15: the format's colour
                                   scale, smaller than SH_C0 so out-of-range base colours survive)
scales       3                     log scale ``b / 16 - 10``
rotations    4 (v1, v2: 3)         v3: "smallest three": the largest of x y z w dropped (made positive), its
                                   index in bits 30-31, the other three in ascending index order from bits 20-29
                                   down to 0-9, each a sign bit (bit 9) and a 9-bit magnitude of ``|q| / sqrt(2)``.
                                   v1, v2: x y z as ``b / 127.5 - 1``, w rebuilt non-negative.
SH           3 x (K - 1)           higher SH bands, channel fastest (r g b of one coefficient, then the next):
                                   ``(b - 128) / 128``; degree-1 values are written rounded to 5 bits, the rest to 4.
===========  ====================  ===========================================================================

Header: ``magic`` 0x5053474e ("NGSP"), ``version``, ``numPoints``, ``shDegree`` (0-3), ``fractionalBits``,
``flags`` (0x1: trained with antialiasing), ``reserved`` (0). Coordinates are stored RUB (x right, y up, z back),
which is this project's frame (glTF, Y up), so nothing is flipped either way. Version 4 (zstd, a table of
contents) is refused with a message saying so.
"""

from __future__ import annotations

import gzip
import struct
import zlib
from pathlib import Path

import numpy as np
import torch

from pipeline.errors import InvalidInput
from pipeline.render.splat_ply import SplatCloud

SPZ_MAGIC = 0x5053474E
"""b"NGSP" read as a little-endian uint32."""
HEADER = struct.Struct("<IIIBBBB")
WRITE_VERSION = 3
READ_VERSIONS = (1, 2, 3)
FRACTIONAL_BITS = 12
"""Positions written at 1/4096 m steps (0.12 mm worst error), within +/-2048 m: the reference library's default."""
COLOR_SCALE = 0.15
FLAG_ANTIALIASED = 0x1
ANTIALIASED_ON_WRITE = True
"""This project trains its Gaussians through the antialiased rasteriser (``render_gaussians``'s default mode), so
the files it writes say so; a viewer that knows the flag applies the same pixel filter."""
SH1_BITS = 5
SH_REST_BITS = 4
MAX_POINTS = 10_000_000
"""More Gaussians than this is refused before any is decoded (the reference reader's cap): a small gzip file can
claim, and inflate to, far more than a real capture holds."""
_INT24_MAX = (1 << 23) - 1
_SQRT1_2 = float(np.sqrt(0.5))
_ROT_MASK = (1 << 9) - 1


def _sh_coeffs(degree: int) -> int:
    """Coefficients per colour channel, the degree-0 one included."""
    return (degree + 1) ** 2


def _stored_order(largest: int) -> list[int]:
    """Indices (0..3 = x y z w) of the three components a v3 rotation stores, in ascending order (bits 20-29 hold
    the first, bits 0-9 the last)."""
    return [i for i in range(4) if i != largest]


def _field(path: Path) -> str:
    return path.name or "spz"


def read_spz(path: str | Path) -> SplatCloud:
    """Read an ``.spz`` file (version 1, 2 or 3, SH degree 0-3) into activated tensors (``SplatCloud``).

    Raises:
        InvalidInput: naming the file, when it is not gzip, not spz, of another version, or shorter than its
            header says.
    """
    path = Path(path)
    name = _field(path)
    try:
        with gzip.open(path, "rb") as stream:
            header = stream.read(HEADER.size)
            if len(header) < HEADER.size:
                raise InvalidInput(f"{name}: expected a 16-byte spz header, the file holds {len(header)} bytes",
                                   field=name)
            magic, version, n, degree, fractional_bits, flags, _reserved = HEADER.unpack(header)
            if magic != SPZ_MAGIC:
                raise InvalidInput(f"{name}: not an spz file (magic {magic:#010x}, expected {SPZ_MAGIC:#010x})",
                                   field=name)
            if version not in READ_VERSIONS:
                raise InvalidInput(f"{name}: spz version {version} is not supported; expected one of "
                                   f"{', '.join(map(str, READ_VERSIONS))} (convert newer files to version 3 "
                                   f"with Niantic's spz tools)", field=name)
            if degree > 3:
                raise InvalidInput(f"{name}: SH degree {degree}, expected 0 to 3", field=name)
            if n > MAX_POINTS:
                raise InvalidInput(f"{name}: {n} Gaussians, more than the {MAX_POINTS} this reader accepts",
                                   field=name)
            n_rest = _sh_coeffs(degree) - 1
            sizes = {"positions": 6 if version == 1 else 9, "alphas": 1, "colours": 3, "scales": 3,
                     "rotations": 4 if version == 3 else 3, "sh": 3 * n_rest}
            expected = n * sum(sizes.values())
            body = stream.read(expected)
    except (gzip.BadGzipFile, EOFError, zlib.error) as exc:
        raise InvalidInput(f"{name}: not a readable gzip stream ({exc})", field=name) from None
    except OSError as exc:
        raise InvalidInput(f"{name}: could not be read ({exc})", field=name) from None
    if len(body) < expected:
        raise InvalidInput(f"{name}: truncated: {n} Gaussians need {expected} bytes after the header, "
                           f"the file holds {len(body)}", field=name)
    arrays: dict[str, np.ndarray] = {}
    offset = 0
    raw = np.frombuffer(body, dtype=np.uint8)
    for key, size in sizes.items():
        arrays[key] = raw[offset:offset + n * size].reshape(n, size)
        offset += n * size

    if version == 1:
        means = arrays["positions"].copy().view("<f2").astype(np.float64)
    else:
        means = _decode_int24(arrays["positions"].reshape(n, 3, 3)) / float(1 << fractional_bits)
    opacities = arrays["alphas"][:, 0] / 255.0
    dc = (arrays["colours"] / 255.0 - 0.5) / COLOR_SCALE
    scales = np.exp(arrays["scales"] / 16.0 - 10.0)
    xyzw = _decode_rotations_v3(arrays["rotations"]) if version == 3 else _decode_rotations_v2(arrays["rotations"])
    rest = (arrays["sh"].astype(np.float64) - 128.0) / 128.0
    sh = np.concatenate([dc[:, None, :], rest.reshape(n, n_rest, 3)], axis=1)

    def tensor(values: np.ndarray) -> torch.Tensor:
        return torch.from_numpy(np.ascontiguousarray(values, dtype=np.float32))

    return SplatCloud(means=tensor(means), quats=tensor(xyzw[:, [3, 0, 1, 2]]), scales=tensor(scales),
                      opacities=tensor(opacities), sh=tensor(sh))


def _decode_int24(triples: np.ndarray) -> np.ndarray:
    """``[..., 3]`` little-endian byte triples -> signed integers (sign-extended from bit 23)."""
    t = triples.astype(np.int64)
    value = t[..., 0] | (t[..., 1] << 8) | (t[..., 2] << 16)
    return np.where(value & 0x800000, value - (1 << 24), value).astype(np.float64)


def _decode_rotations_v2(raw: np.ndarray) -> np.ndarray:
    xyz = raw.astype(np.float64) / 127.5 - 1.0
    w = np.sqrt(np.maximum(0.0, 1.0 - (xyz ** 2).sum(axis=1)))
    return np.concatenate([xyz, w[:, None]], axis=1)


def _decode_rotations_v3(raw: np.ndarray) -> np.ndarray:
    packed = raw.astype(np.uint32)
    word = packed[:, 0] | (packed[:, 1] << 8) | (packed[:, 2] << 16) | (packed[:, 3] << 24)
    largest = (word >> 30).astype(np.int64)
    order = np.array([_stored_order(i) for i in range(4)])[largest]  # [N, 3]
    xyzw = np.zeros((len(word), 4))
    rows = np.arange(len(word))
    for slot in range(3):  # slot 0 = bits 0-9 = the last stored index
        bits = (word >> (10 * slot)) & 0x3FF
        magnitude = _SQRT1_2 * (bits & _ROT_MASK) / _ROT_MASK
        xyzw[rows, order[:, 2 - slot]] = np.where(bits & 0x200, -magnitude, magnitude)
    xyzw[rows, largest] = np.sqrt(np.maximum(0.0, 1.0 - (xyzw ** 2).sum(axis=1)))
    return xyzw


def write_spz(path: str | Path, cloud: SplatCloud) -> None:
    """Write ``cloud`` as an spz version 3 file (positions at ``FRACTIONAL_BITS``, SH degree from ``cloud.sh``).

    Raises:
        InvalidInput: naming the field, when shapes disagree, a value is not finite, a coordinate lies beyond what
            24-bit fixed point holds, or a rotation is all zeros.
    """
    n = len(cloud)
    expected = {"means": (n, 3), "quats": (n, 4), "scales": (n, 3), "opacities": (n,)}
    for key, shape in expected.items():
        if tuple(getattr(cloud, key).shape) != shape:
            raise InvalidInput(f"{key}: expected shape {list(shape)}, got {list(getattr(cloud, key).shape)}",
                               field=key)
    n_coeffs = int(cloud.sh.shape[1]) if cloud.sh.dim() == 3 else -1
    if tuple(cloud.sh.shape) != (n, n_coeffs, 3) or n_coeffs not in (1, 4, 9, 16):
        raise InvalidInput(f"sh: expected [{n}, K, 3] with K in 1, 4, 9, 16, got {list(cloud.sh.shape)}", field="sh")
    values = {key: getattr(cloud, key).detach().cpu().double().numpy() for key in (*expected, "sh")}
    for key, array in values.items():
        if not np.isfinite(array).all():
            raise InvalidInput(f"{key}: expected finite numbers, got NaN or infinity", field=key)

    fixed = np.rint(values["means"] * (1 << FRACTIONAL_BITS)).astype(np.int64)
    if n and np.abs(fixed).max() > _INT24_MAX:
        limit_m = _INT24_MAX / (1 << FRACTIONAL_BITS)
        raise InvalidInput(f"means: a coordinate of {np.abs(values['means']).max():.1f} m lies beyond the "
                           f"+/-{limit_m:.0f} m spz holds at {FRACTIONAL_BITS} fractional bits", field="means")
    positions = (fixed.astype("<i4").view(np.uint8).reshape(n, 3, 4)[:, :, :3]).reshape(n, 9)
    alphas = _to_byte(values["opacities"] * 255.0)[:, None]
    colours = _to_byte(values["sh"][:, 0, :] * (COLOR_SCALE * 255.0) + 127.5)
    # Zero or negative scales become the smallest one the format holds (exp(-10) m) rather than log(0).
    scales = _to_byte((np.log(np.maximum(values["scales"], 1e-30)) + 10.0) * 16.0)
    rotations = _encode_rotations_v3(values["quats"][:, [1, 2, 3, 0]])
    rest = values["sh"][:, 1:, :].reshape(n, -1)
    sh = np.concatenate([_quantise_sh(rest[:, :9], SH1_BITS), _quantise_sh(rest[:, 9:], SH_REST_BITS)], axis=1)

    degree = int(round(np.sqrt(n_coeffs))) - 1
    flags = FLAG_ANTIALIASED if ANTIALIASED_ON_WRITE else 0
    header = HEADER.pack(SPZ_MAGIC, WRITE_VERSION, n, degree, FRACTIONAL_BITS, flags, 0)
    body = b"".join(np.ascontiguousarray(a, dtype=np.uint8).tobytes()
                    for a in (positions, alphas, colours, scales, rotations, sh))
    # mtime=0: the same Gaussians give the same bytes (artifacts compare by content).
    Path(path).write_bytes(gzip.compress(header + body, compresslevel=6, mtime=0))


def _to_byte(values: np.ndarray) -> np.ndarray:
    return np.clip(np.rint(values), 0, 255).astype(np.uint8)


def _quantise_sh(values: np.ndarray, bits: int) -> np.ndarray:
    """``(b - 128) / 128`` encoding, rounded to a multiple of ``2**(8 - bits)``: the low bits carry little that a
    viewer shows, and zeros compress."""
    step = 1 << (8 - bits)
    q = np.rint(values * 128.0) + 128.0
    return np.clip(np.floor((q + step / 2) / step) * step, 0, 255).astype(np.uint8)


def _encode_rotations_v3(xyzw: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(xyzw, axis=1)
    if len(norm) and norm.min() < 1e-12:
        raise InvalidInput("quats: expected non-zero quaternions, got one of length 0", field="quats")
    q = xyzw / norm[:, None]
    rows = np.arange(len(q))
    largest = np.abs(q).argmax(axis=1)
    # q and -q are the same rotation: make the dropped component positive so it needs no sign.
    q = np.where(q[rows, largest][:, None] < 0, -q, q)
    order = np.array([_stored_order(i) for i in range(4)])[largest]
    word = largest.astype(np.uint64) << np.uint64(30)
    for slot in range(3):
        component = q[rows, order[:, 2 - slot]]
        magnitude = np.minimum(np.floor(_ROT_MASK * np.abs(component) / _SQRT1_2 + 0.5), _ROT_MASK)
        bits = magnitude.astype(np.uint64) | np.where(component < 0, np.uint64(0x200), np.uint64(0))
        word |= bits << np.uint64(10 * slot)
    return word.astype("<u4").view(np.uint8).reshape(len(q), 4)
