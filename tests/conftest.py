"""Session-wide test settings. Per-area fixtures live in each tests/<area>/conftest.py."""

import os
import tempfile

# No model hub here or in CI: any code path that would reach one must fail fast instead of hanging.
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
# Before anything loads torch: see pipeline/__init__.py.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

# One sewing cache per test run, shared by its test processes and the job workers they start (xdist gives them one
# run id): each garment is sewn once a run, and a run never takes a garment a previous run's code sewed, so a
# test that needs a long template stage (the fault campaign's window) gets one here as in CI.
_RUN = os.environ.get("PYTEST_XDIST_TESTRUNUID") or f"solo-{os.getpid()}"
os.environ.setdefault("GARMENTDREAMER_SEW_CACHE_DIR", os.path.join(tempfile.gettempdir(), f"garmentdreamer-sewn-{_RUN}"))

LONGEST_FILES = ("tests/sewing/test_tops.py", "tests/cloth/test_cloth_physics.py",
                 "tests/service/test_cli_service_parity.py", "tests/service/test_fault_campaign.py",
                 "tests/sewing/test_bottoms.py", "tests/sewing/test_sewn.py", "tests/drape/test_sewn_drape.py")
"""Files of 1.5-4 minutes each (the durations `make test` prints)."""


def pytest_collection_modifyitems(config, items):
    # `make test`'s two processes take whole files in collection order: the longest go first, so neither process is
    # left running one of them alone at the end (the tops file, collected late, kept one process 3 min after the other)
    rank = {path: k for k, path in enumerate(LONGEST_FILES)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("::")[0], len(rank)))
