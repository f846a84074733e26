"""docker-compose.yml, read as Compose reads it (no Docker engine here): restarts, profiles, pinned images, no
well-known credentials or unauthenticated admin ports, worker health checks and stop grace periods."""

from __future__ import annotations

import re

import pytest
import yaml

from tests.service.servers import REPO

TEXT = (REPO / "docker-compose.yml").read_text()
COMPOSE = yaml.safe_load(TEXT)
SERVICES = COMPOSE["services"]
WORKERS = ("worker-cpu", "worker-gpu")
PINNED = re.compile(r"^[\w./-]+:\d+\.\d+[\w.-]*$")  # name:MAJOR.MINOR[...]: never latest, never a bare major


def _seconds(duration: str) -> float:
    units = {"s": 1, "m": 60, "h": 3600}
    return sum(float(n) * units[u] for n, u in re.findall(r"(\d+(?:\.\d+)?)([smh])", duration))


def _published(service: dict) -> list[str]:
    return [str(p) for p in service.get("ports", [])]


@pytest.mark.parametrize("name", sorted(SERVICES))
def test_every_service_restarts_after_a_crash_or_reboot(name):
    assert SERVICES[name].get("restart") in ("unless-stopped", "always", "on-failure"), name


def test_the_gpu_worker_runs_only_with_its_profile():
    assert SERVICES["worker-gpu"].get("profiles") == ["gpu"]
    plain = [name for name, s in SERVICES.items() if not s.get("profiles")]
    assert "worker-cpu" in plain and "api" in plain  # `docker compose up` still runs a whole service
    assert not [name for name in plain if SERVICES[name].get("runtime") == "nvidia" or "deploy" in SERVICES[name]]


def test_images_are_pinned():
    external = {name: s["image"] for name, s in SERVICES.items() if "build" not in s and not
                s["image"].startswith("garmentdreamer")}
    assert set(external) == {"redis", "postgres", "s3", "flower"}
    for name, image in external.items():
        assert PINNED.match(image), f"{name}: {image} is not pinned to a version"
    base = re.search(r"^\s*FROM (\S+)", TEXT, re.M).group(1)
    assert PINNED.match(base), base
    assert ":latest" not in TEXT


def test_no_well_known_s3_secret_and_the_service_identity_is_scoped_to_its_bucket():
    assert re.search(r"GARMENTDREAMER_S3_SECRET_ACCESS_KEY:-", TEXT) is None  # no default secret anywhere
    assert "${GARMENTDREAMER_S3_SECRET_ACCESS_KEY:?" in TEXT
    identities = COMPOSE["configs"]["s3-identities"]["content"]
    actions = re.findall(r'"((?:Admin|Read|Write|List|Tagging)[^"]*)"', identities)
    assert actions and all(a.endswith(":${GARMENTDREAMER_S3_BUCKET:-garmentdreamer}") for a in actions), actions
    for port in _published(SERVICES["s3"]):
        assert port.startswith("${S3_PUBLISH_ADDRESS:-127.0.0.1}:"), port


def test_flower_is_off_by_default_and_never_on_a_public_port():
    flower = SERVICES["flower"]
    assert flower.get("profiles") == ["monitoring"]
    assert _published(flower) and all(p.startswith("127.0.0.1:") for p in _published(flower))
    assert "FLOWER_BASIC_AUTH" in flower["environment"]


@pytest.mark.parametrize("name", WORKERS)
def test_workers_have_a_health_check_and_a_stop_grace_period(name):
    worker = SERVICES[name]
    check = worker["healthcheck"]
    queue_name = worker["command"][worker["command"].index("-n") + 1].split("@")[0]
    assert "inspect ping" in " ".join(check["test"]) and f"-d {queue_name}@$$HOSTNAME" in " ".join(check["test"])
    assert _seconds(check["interval"]) >= 10 and check["retries"] >= 1
    assert worker.get("stop_signal", "SIGTERM") == "SIGTERM"
    assert _seconds(worker["stop_grace_period"]) >= 60  # Celery's warm shutdown lets a short stage finish


def test_api_and_datastores_have_health_checks():
    for name in ("redis", "postgres", "s3", "api"):
        assert SERVICES[name]["healthcheck"]["test"], name


def test_the_services_get_the_retention_and_webhook_settings():
    env = COMPOSE["x-service-env"]
    for name in ("JOB_RETENTION_S", "WEBHOOK_SECRETS", "WEBHOOK_ALLOW_PRIVATE", "WEBHOOK_MAX_ATTEMPTS",
                 "WEBHOOK_RETRY_S", "WEBHOOK_TIMEOUT_S"):
        assert f"GARMENTDREAMER_{name}" in env, name
    for name in ("api", "worker-cpu", "worker-gpu"):  # the API checks callback URLs, the workers' sweepers send
        assert SERVICES[name]["environment"] is env, name
    # no signing secret ships with the file: an empty default means no key may name a callback_url
    assert env["GARMENTDREAMER_WEBHOOK_SECRETS"] == "${GARMENTDREAMER_WEBHOOK_SECRETS:-}"
