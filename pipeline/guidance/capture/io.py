"""Reading the user's capture: a 3DGS PLY (SH degree 0-3) or a compressed ``.spz``, told apart by their first bytes.

A job holds its capture as a job input named ``capture.ply`` or ``capture.spz`` (the command line copies the file the
user names into the job's folder; the API stores the upload under the job's ``input/`` prefix). The file's own name
and extension are not trusted: a PLY starts with ``ply\\n``, an ``.spz`` is gzip (``1f 8b``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pipeline.errors import InvalidInput
from pipeline.render.splat_ply import SplatCloud, read_splat_ply

CAPTURE_FIELD = "capture"
"""The job option (and the upload's form field) that names the capture: every error about it names this field."""
CAPTURE_FILES: dict[str, str] = {"ply": "capture.ply", "spz": "capture.spz"}
"""Format -> the job input's file name in the stage's working folder."""

_PLY_MAGIC = b"ply"
_GZIP_MAGIC = b"\x1f\x8b"


def sniff_format(head: bytes) -> str:
    """``"ply"`` or ``"spz"`` from a file's first bytes; anything else is refused, naming the field ``capture``."""
    if head[:3] == _PLY_MAGIC and head[3:4] in (b"\n", b"\r"):
        return "ply"
    if head[:2] == _GZIP_MAGIC:
        return "spz"
    shown = head[:8].hex(" ") or "an empty file"
    raise InvalidInput(
        f"{CAPTURE_FIELD}: expected a 3D Gaussian splat as a PLY (starts with 'ply') or a .spz (gzip), got {shown}",
        field=CAPTURE_FIELD)


def capture_format(path: Path) -> str:
    """The format of the file at ``path`` (see ``sniff_format``); a missing file is refused naming ``capture``."""
    try:
        with open(path, "rb") as handle:
            return sniff_format(handle.read(8))
    except OSError as exc:
        raise InvalidInput(f"{CAPTURE_FIELD}: cannot read {path.name} ({exc.strerror})", field=CAPTURE_FIELD) from None


def find_capture(workdir: Path) -> Path:
    """The job's capture input in ``workdir``; none there means the job chose ``guidance=capture`` without one."""
    for name in CAPTURE_FILES.values():
        if (workdir / name).is_file():
            return workdir / name
    raise InvalidInput(
        f"{CAPTURE_FIELD}: guidance=capture needs a capture file (a 3DGS .ply or .spz); none was given",
        field=CAPTURE_FIELD)


def _read_spz(path: Path) -> SplatCloud:
    try:
        from pipeline.render.spz import read_spz  # written beside the .spz export; imported only for .spz files
    except ImportError as exc:
        raise InvalidInput(f"{CAPTURE_FIELD}: .spz captures cannot be read by this installation ({exc}); "
                           "export the splat as a 3DGS .ply instead", field=CAPTURE_FIELD) from None
    try:
        return read_spz(path)
    except InvalidInput as exc:
        raise InvalidInput(f"{CAPTURE_FIELD}: {exc.message}", field=CAPTURE_FIELD) from None
    except (OSError, ValueError, EOFError) as exc:  # a damaged gzip stream or a short payload
        raise InvalidInput(f"{CAPTURE_FIELD}: not a readable .spz ({exc})", field=CAPTURE_FIELD) from None


def read_capture(path: Path) -> SplatCloud:
    """The Gaussians of a capture file, as the renderer takes them; at least one finite Gaussian, or refused."""
    fmt = capture_format(path)
    cloud = read_splat_ply(path, field=CAPTURE_FIELD) if fmt == "ply" else _read_spz(path)
    if len(cloud) == 0:
        raise InvalidInput(f"{CAPTURE_FIELD}: the {fmt.upper()} holds no Gaussians (0 vertices)", field=CAPTURE_FIELD)
    finite = np.isfinite(cloud.means.numpy()).all(1) & np.isfinite(cloud.scales.numpy()).all(1) \
        & np.isfinite(cloud.opacities.numpy()) & np.isfinite(cloud.quats.numpy()).all(1)
    if not finite.any():
        raise InvalidInput(f"{CAPTURE_FIELD}: none of its {len(cloud)} Gaussians has finite values",
                           field=CAPTURE_FIELD)
    return subset(cloud, np.flatnonzero(finite)) if not finite.all() else cloud


def subset(cloud: SplatCloud, index: np.ndarray) -> SplatCloud:
    """The Gaussians ``index`` of ``cloud``."""
    import torch

    ids = torch.as_tensor(np.asarray(index, dtype=np.int64))
    return SplatCloud(means=cloud.means[ids], quats=cloud.quats[ids], scales=cloud.scales[ids],
                      opacities=cloud.opacities[ids], sh=cloud.sh[ids])
