"""Session-wide test settings. Per-area fixtures live in each tests/<area>/conftest.py."""

import os

# No model hub here or in CI: any code path that would reach one must fail fast instead of hanging.
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
# Before anything loads torch: see pipeline/__init__.py.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
