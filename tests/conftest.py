"""Session-wide test settings. Per-area fixtures live in each tests/<area>/conftest.py."""

import os
import shutil
import tempfile

# No model hub here or in CI: any code path that would reach one must fail fast instead of hanging.
os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
# Before anything loads torch: see pipeline/__init__.py.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

# One sewing cache per test run, shared by its test processes and the job workers they start (they inherit this
# environment from the first process, xdist's controller): each garment is sewn once a run, and a run never takes
# a garment an earlier run sewed, so a test whose template stage must be a real sew (the fault campaign's window,
# tests/service/test_worker_jobs.py's kill and cancel) gets one here as in CI.
SEW_CACHE_ENV = "GARMENTDREAMER_SEW_CACHE_DIR"
if SEW_CACHE_ENV not in os.environ:
    os.environ[SEW_CACHE_ENV] = tempfile.mkdtemp(prefix="garmentdreamer-sewn-")
    os.environ["GARMENTDREAMER_TEST_OWNS_SEW_CACHE"] = str(os.getpid())


def pytest_unconfigure(config):
    if os.environ.get("GARMENTDREAMER_TEST_OWNS_SEW_CACHE") == str(os.getpid()):  # the process that made it
        shutil.rmtree(os.environ[SEW_CACHE_ENV], ignore_errors=True)

LONGEST_FILES = ("tests/sewing/test_tops.py", "tests/cloth/test_cloth_physics.py",
                 "tests/service/test_cli_service_parity.py", "tests/service/test_fault_campaign.py",
                 "tests/sewing/test_bottoms.py", "tests/sewing/test_sewn.py", "tests/drape/test_sewn_drape.py")
"""Files of 1.5-4 minutes each (the durations `make test` prints)."""


def pytest_collection_modifyitems(config, items):
    # `make test`'s two processes take whole files in collection order: the longest go first, so neither process is
    # left running one of them alone at the end (the tops file, collected late, kept one process 3 min after the other)
    rank = {path: k for k, path in enumerate(LONGEST_FILES)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("::")[0], len(rank)))
