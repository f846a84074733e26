"""``garmentdreamer serve``: the API and one worker on this machine, with no external servers.

SQLite, the local artifact folder and kombu's filesystem broker, all under the data folder; the worker is a
Celery process running the same task code as the distributed workers, restarted if it dies.
"""

from __future__ import annotations

import ipaddress
import os
import subprocess
import sys
import threading
from pathlib import Path

from pipeline.errors import PipelineError

WORKER_NAME = "embedded@%h"
STOP_GRACE_S = 10


def _is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def worker_command(queues: str = "cpu,gpu") -> list[str]:
    """The embedded worker: one process, both queues, a fixed name (so a restart resumes its own stages)."""
    return [sys.executable, "-m", "celery", "-A", "worker.celery_app:app", "worker", "-Q", queues, "-c", "1",
            "-n", WORKER_NAME, "--without-gossip", "--without-mingle", "-l", "WARNING"]


class WorkerSupervisor:
    """Keeps one worker process running until ``stop()``."""

    def __init__(self, env: dict[str, str]) -> None:
        self.env = env
        self.process: subprocess.Popen | None = None
        self._stopping = threading.Event()
        self._thread = threading.Thread(target=self._watch, name="worker-supervisor", daemon=True)

    def start(self) -> None:
        self.process = subprocess.Popen(worker_command(), env=self.env)
        self._thread.start()

    def _watch(self) -> None:
        while not self._stopping.wait(1.0):
            if self.process is not None and self.process.poll() is not None:
                print(f"garmentdreamer: worker exited ({self.process.returncode}); restarting", file=sys.stderr)
                self.process = subprocess.Popen(worker_command(), env=self.env)

    def stop(self) -> None:
        self._stopping.set()
        if self.process is None or self.process.poll() is not None:
            return
        self.process.terminate()
        try:
            self.process.wait(STOP_GRACE_S)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def serve(host: str = "127.0.0.1", port: int = 8000, data_dir: Path = Path("./data")) -> None:
    """Run the embedded service until interrupted; prints the URL once it listens."""
    import uvicorn

    from api.main import create_app
    from api.request_id import install_request_id_logging
    from worker.migrate import upgrade_database
    from worker.settings import Settings, get_settings

    data_dir = data_dir.resolve()
    os.environ["GARMENTDREAMER_DATA_DIR"] = str(data_dir)
    get_settings.cache_clear()
    settings = Settings()
    if not settings.api_key_list() and not settings.allow_anonymous and not _is_loopback(host):
        raise PipelineError(
            f"--host: without GARMENTDREAMER_API_KEYS the service only binds to 127.0.0.1, got {host!r} "
            "(GARMENTDREAMER_ALLOW_ANONYMOUS=true serves everyone who reaches it)",
            field="host",
        )
    data_dir.mkdir(parents=True, exist_ok=True)
    upgrade_database(settings.resolved_database_url())
    supervisor = WorkerSupervisor(env=dict(os.environ))
    supervisor.start()
    app = create_app(settings)
    shown_host = f"[{host}]" if ":" in host else host

    @app.on_event("startup")
    async def _announce() -> None:
        install_request_id_logging()  # uvicorn.run set its own log handlers up after create_app: tag them too
        print(f"GarmentDreamer is running at http://{shown_host}:{port}/  (API docs: /docs, data: {data_dir})",
              flush=True)

    @app.on_event("shutdown")
    def _stop_worker() -> None:
        # uvicorn re-raises SIGTERM / SIGINT after its shutdown, which ends this process before any ``finally``
        supervisor.stop()

    try:
        uvicorn.run(app, host=host, port=port, log_level="warning")
    finally:
        supervisor.stop()
