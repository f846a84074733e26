"""The API process never imports torch; the SDK imports nothing of the server."""

from __future__ import annotations

import subprocess
import sys

from tests.service.servers import REPO


def _modules_after(code: str) -> set[str]:
    probe = code + "\nimport sys\nprint('\\n'.join(sorted(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return set(done.stdout.split())


def test_api_app_does_not_import_torch():
    modules = _modules_after("from api.main import create_app\napp = create_app()\nimport api.embedded")
    assert "fastapi" in modules and "worker.celery_config" in modules
    assert "worker.celery_app" not in modules  # no app built from the environment at import
    assert "torch" not in modules
    assert "worker.tasks" not in modules  # the API sends tasks by name


def test_sdk_needs_only_httpx():
    modules = _modules_after("import garmentdreamer_client, garmentdreamer_client.cli")
    assert "httpx" in modules
    assert not {m for m in modules if m.split(".")[0] in {"torch", "pipeline", "worker", "api", "fastapi",
                                                           "sqlalchemy", "celery", "pydantic"}}
