"""Every setting is documented in the README, and docker-compose sets only settings that exist."""

from __future__ import annotations

import re

from tests.service.servers import REPO
from worker.settings import Settings

VARIABLE = re.compile(r"GARMENTDREAMER_([A-Z0-9_]+)")


def _setting_names() -> set[str]:
    return {name.upper() for name in Settings.model_fields}


def test_readme_documents_every_setting():
    readme = (REPO / "README.md").read_text()
    table = readme[readme.index("## Settings"):]
    documented = set(VARIABLE.findall(table))
    for row in re.findall(r"`GARMENTDREAMER_[A-Z0-9_]+`, `\.\.\._([A-Z0-9_]+)`", table):
        documented.add(row)  # rows naming two variables abbreviate the second one
    assert _setting_names() - documented == set()


def test_compose_sets_only_known_settings():
    compose = (REPO / "docker-compose.yml").read_text()
    used = set(VARIABLE.findall(compose))
    assert used - _setting_names() == set()
    assert {"DATABASE_URL", "BROKER_URL", "REDIS_URL", "STORE", "S3_ENDPOINT_URL", "API_KEYS"} <= used
