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

LONGEST_FILES = ("tests/sewing/test_tops.py", "tests/cloth/test_cloth_physics.py",
                 "tests/service/test_cli_service_parity.py", "tests/service/test_fault_campaign.py",
                 "tests/sewing/test_bottoms.py", "tests/sewing/test_sewn.py", "tests/drape/test_sewn_drape.py")
"""Files of 1.5-4 minutes each (the durations `make test` prints)."""


def pytest_collection_modifyitems(config, items):
    # `make test`'s two processes take whole files in collection order: the longest go first, so neither process is
    # left running one of them alone at the end (the tops file, collected late, kept one process 3 min after the other)
    rank = {path: k for k, path in enumerate(LONGEST_FILES)}
    items.sort(key=lambda item: rank.get(item.nodeid.split("::")[0], len(rank)))
