"""Every setting is documented in the README, and docker-compose sets only settings that exist."""

from __future__ import annotations

import os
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


def _pipeline_variables() -> set[str]:
    """The variables the pipeline reads itself (its cache folders): a deployment may set them too."""
    return {name for path in (REPO / "pipeline").rglob("*.py") for name in VARIABLE.findall(path.read_text())}


def test_compose_sets_only_known_settings():
    compose = (REPO / "docker-compose.yml").read_text()
    used = set(VARIABLE.findall(compose))
    assert used - _setting_names() - _pipeline_variables() == set()
    assert "CACHE_DIR" in used and "CACHE_DIR" not in _setting_names()  # the pipeline's, on the workers' volumes
    assert {"DATABASE_URL", "BROKER_URL", "REDIS_URL", "STORE", "S3_ENDPOINT_URL", "API_KEYS"} <= used


COMPOSE_DEFAULT = re.compile(r"^\s*GARMENTDREAMER_([A-Z0-9_]+): \$\{GARMENTDREAMER_\1:-([^}]*)\}\s*$", re.M)
DEPLOYMENT_VALUES = {"S3_ACCESS_KEY_ID", "S3_PUBLIC_ENDPOINT_URL"}
"""Settings compose deliberately sets to its own deployment's value (its S3 identity, its published port)."""


def test_compose_defaults_are_the_services_own_defaults(monkeypatch):
    """A ``${GARMENTDREAMER_X:-default}`` in compose, read as the service reads the environment, gives the setting's
    documented default: leaving a variable unset means the same under compose as anywhere else."""
    compose = (REPO / "docker-compose.yml").read_text()
    defaults = dict(COMPOSE_DEFAULT.findall(compose))
    assert {"JOB_RETENTION_S", "WEBHOOK_SECRETS", "WEBHOOK_ALLOW_PRIVATE", "WEBHOOK_MAX_ATTEMPTS", "WEBHOOK_RETRY_S",
            "WEBHOOK_TIMEOUT_S"} <= set(defaults)
    for name in list(os.environ):
        if name.startswith("GARMENTDREAMER_"):
            monkeypatch.delenv(name)
    plain = Settings()
    for name, value in defaults.items():
        if name in DEPLOYMENT_VALUES:
            continue
        monkeypatch.setenv(f"GARMENTDREAMER_{name}", value)
        assert getattr(Settings(), name.lower()) == getattr(plain, name.lower()), name
        monkeypatch.delenv(f"GARMENTDREAMER_{name}")


def test_readme_gives_the_retention_and_webhook_defaults():
    readme = (REPO / "README.md").read_text()
    rows = {m[0]: m[1] for m in re.findall(r"^\| `GARMENTDREAMER_([A-Z0-9_]+)` \| `([^`]*)`", readme, re.M)}
    fields = Settings.model_fields
    for name in ("JOB_RETENTION_S", "WEBHOOK_MAX_ATTEMPTS", "WEBHOOK_RETRY_S", "WEBHOOK_TIMEOUT_S"):
        assert float(rows[name]) == fields[name.lower()].default, name
    assert rows["WEBHOOK_ALLOW_PRIVATE"] == "false" and rows["WEBHOOK_SECRETS"] == "{}"
