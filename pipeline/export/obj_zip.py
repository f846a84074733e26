"""garment_obj.zip: the OBJ, its MTL and the textures the MTL names, in one download.

An OBJ is unusable without its MTL and textures beside it under the names the MTL gives, so users (and the
service's job outputs) get them as one archive. Written by the export stage, so the command line and the service
give the same file, stored and checksummed like every other artifact. The archive is deterministic (fixed entry
times and permissions, a fixed order): the same garment gives the same bytes.
"""

from __future__ import annotations

import zipfile
from collections.abc import Sequence
from pathlib import Path

FIXED_TIME = (1980, 1, 1, 0, 0, 0)
"""The earliest time ZIP can store: entry times never depend on when the garment was made."""
ENTRY_MODE = 0o644


def write_obj_zip(zip_path: Path, members: Sequence[Path]) -> int:
    """Write ``members`` (flat, under their own names, in this order) to ``zip_path``; returns its size in bytes.

    Text (OBJ, MTL) is deflated; PNGs are stored as they are (already compressed).
    """
    with zipfile.ZipFile(zip_path, "w") as archive:
        for member in members:
            info = zipfile.ZipInfo(member.name, date_time=FIXED_TIME)
            info.external_attr = ENTRY_MODE << 16
            info.compress_type = zipfile.ZIP_STORED if member.suffix == ".png" else zipfile.ZIP_DEFLATED
            archive.writestr(info, member.read_bytes())
    return zip_path.stat().st_size
