"""Session-wide test settings. Per-area fixtures live in each tests/<area>/conftest.py."""

import os

# No model hub here or in CI: any code path that would reach one must fail fast instead of hanging.
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
# Before anything loads torch: see pipeline/__init__.py.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
# Jobs in tests that are not about the template (service, export, drape...) take the distance-field template:
# sewing one costs 30-60 s of cloth simulation on these 2 cores, and the suite submits dozens of jobs. The sewn
# route is tested in tests/sewing (and end to end there) with this setting overridden.
os.environ.setdefault("GARMENTDREAMER_TEMPLATE_DEFAULT", "field")
