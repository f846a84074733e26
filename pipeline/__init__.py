"""GarmentDreamer as a plain library: prompt -> spec -> template -> ... -> exports.

Runs without the service: ``garmentdreamer generate`` or ``python -m pipeline generate``.
"""

import os
import sys

# OpenMP reads its wait policy once, when torch loads: with the default (spinning) policy torch's idle threads fight
# the numba kernels for the 2 cores (a mesh step measured 8.9 s instead of 0.88 s; see pipeline/render/_threads.py).
# Every entry point imports this package before torch, so this is the one place to ask for sleeping idle threads.
if "torch" not in sys.modules:
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"
