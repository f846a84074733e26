"""Normals tests reuse the tiny diffusion builders and garment fixtures of the guidance tests."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "guidance"))
