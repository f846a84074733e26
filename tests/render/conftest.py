"""Render tests: ask OpenMP for passive waiting before torch loads (see pipeline/render/_threads.py)."""

import os
import sys

if "torch" not in sys.modules:
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
