"""Real servers for the service tests: an S3 server (seaweedfs), Celery worker processes, a live uvicorn API."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import uvicorn

REPO = Path(__file__).resolve().parents[2]


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def settings_env(config: dict[str, Any]) -> dict[str, str]:
    """``GARMENTDREAMER_*`` variables for a settings mapping (what a worker process reads)."""
    import json

    env = {}
    for key, value in config.items():
        env[f"GARMENTDREAMER_{key.upper()}"] = json.dumps(value) if isinstance(value, dict) else str(value)
    return env


def wait_for(predicate, timeout_s: float, interval_s: float = 0.05, what: str = "condition"):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(interval_s)
    raise TimeoutError(f"{what} not reached within {timeout_s} s")


SEAWEED_VOLUMES = 16
"""Volume slots of the test S3 server. Each collection grows 7 volumes at its first write, and the filer's own
data (collection "") is one: with 4 slots, a run whose first bucket write came a minute after the server started
found every slot taken by the filer's collection and every upload failed ("No writable volumes")."""


class SeaweedS3:
    """``weed server -s3`` on loopback with free ports; ``endpoint`` once started."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.process: subprocess.Popen | None = None
        self.endpoint = ""
        self.ports: dict[str, tuple[int, int]] = {}

    def start(self, timeout_s: float = 60.0, ports: dict[str, tuple[int, int]] | None = None) -> None:
        """Start on free ports, or on ``ports`` (a restart: same endpoint, same data folder)."""
        weed = shutil.which("weed") or str(Path(sys.executable).with_name("weed"))
        ports = ports or {name: (free_port(), free_port()) for name in ("master", "volume", "filer", "s3")}
        self.ports = ports
        args = [weed, "server", "-ip=127.0.0.1", "-ip.bind=127.0.0.1", f"-dir={self.folder}", "-s3",
                f"-volume.max={SEAWEED_VOLUMES}", "-master.telemetry=false", "-s3.port.iceberg=0", "-s3.port.lance=0"]
        for name, (http_port, grpc_port) in ports.items():
            args += [f"-{name}.port={http_port}", f"-{name}.port.grpc={grpc_port}"]
        self.folder.mkdir(parents=True, exist_ok=True)
        log = (self.folder / "weed.log").open("wb")
        self.process = subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        self.endpoint = f"http://127.0.0.1:{ports['s3'][0]}"
        import boto3

        client = boto3.client("s3", endpoint_url=self.endpoint, region_name="us-east-1",
                              aws_access_key_id="test", aws_secret_access_key="test")

        def bucket_made() -> bool:
            if self.process.poll() is not None:
                raise RuntimeError(f"weed exited ({self.process.returncode}); see {self.folder / 'weed.log'}")
            try:
                client.create_bucket(Bucket="garmentdreamer-test")
                return True
            except client.exceptions.BucketAlreadyOwnedByYou:
                return True  # a restart on the same folder
            except client.exceptions.BucketAlreadyExists:
                return True
            except Exception:
                return False

        wait_for(bucket_made, timeout_s, 0.3, "S3 server up")

    def stop(self) -> None:
        stop_process_group(self.process, grace_s=3.0)  # its data folder is thrown away: no need to flush


def stop_process_group(process: subprocess.Popen | None, grace_s: float = 10.0) -> None:
    if process is None or process.poll() is not None:
        return
    try:
        os.killpg(process.pid, signal.SIGTERM)
        process.wait(grace_s)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    except ProcessLookupError:
        pass


class WorkerProcess:
    """A real Celery worker (its own process group, so SIGKILL takes the pool children with it)."""

    def __init__(self, env: dict[str, str], log_path: Path, name: str, queues: str = "cpu,gpu") -> None:
        self.env, self.log_path, self.name, self.queues = env, log_path, name, queues
        self.process: subprocess.Popen | None = None

    def start(self, timeout_s: float = 60.0) -> "WorkerProcess":
        full_env = {**os.environ, **self.env}
        self._offset = self.log_path.stat().st_size if self.log_path.exists() else 0
        log = self.log_path.open("ab")
        self.process = subprocess.Popen(
            [sys.executable, "-m", "celery", "-A", "worker.celery_app:app", "worker", "-Q", self.queues, "-c", "1",
             "-n", self.name, "--without-gossip", "--without-mingle", "--without-heartbeat", "-l", "INFO"],
            cwd=REPO, env=full_env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
        )

        def ready() -> bool:
            if self.process.poll() is not None:
                raise RuntimeError(f"worker exited ({self.process.returncode}): {self.log_tail()}")
            with self.log_path.open("rb") as handle:
                handle.seek(self._offset)
                return b" ready." in handle.read()

        wait_for(ready, timeout_s, 0.1, "worker ready")
        return self

    def log_tail(self, chars: int = 3000) -> str:
        return self.log_path.read_text(errors="replace")[-chars:] if self.log_path.exists() else ""

    def kill(self) -> None:
        """SIGKILL the whole worker (main process and pool children), as a machine dying would."""
        os.killpg(self.process.pid, signal.SIGKILL)
        self.process.wait()

    def stop(self) -> None:
        # a test's worker has nothing left to finish: a short warm-shutdown grace, then the whole group goes
        stop_process_group(self.process, grace_s=3.0)


class LiveServer:
    """The API app served by uvicorn in a thread on a free loopback port."""

    def __init__(self, app) -> None:
        self.port = free_port()
        self.url = f"http://127.0.0.1:{self.port}"
        self.server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=self.port, log_level="warning",
                                                    lifespan="off"))
        self.thread = threading.Thread(target=self.server.run, daemon=True)

    def __enter__(self) -> "LiveServer":
        self.thread.start()
        wait_for(lambda: self.server.started, 20, 0.05, "uvicorn started")
        return self

    def __exit__(self, *exc) -> None:
        self.server.should_exit = True
        self.thread.join(10)


def _wait_until_serving(url: str, process: subprocess.Popen, log_path: Path, timeout_s: float) -> None:
    import httpx

    def up() -> bool:
        if process.poll() is not None:
            raise RuntimeError(f"`garmentdreamer serve` exited with {process.returncode}:\n"
                               f"{log_path.read_text()[-3000:]}")
        try:
            return httpx.get(f"{url}/healthz", timeout=1.0).status_code == 200
        except httpx.HTTPError:
            return False

    try:
        wait_for(up, timeout_s, 0.25, "`garmentdreamer serve` up")
    except TimeoutError as exc:
        raise TimeoutError(f"{exc}:\n{log_path.read_text()[-3000:]}") from None


def stop_serve(process: subprocess.Popen) -> None:
    """Stop `serve` as a user would (SIGTERM: it stops its worker), then anything left in its process group.

    The group is the one ``start_new_session`` made for this server, so only processes the tests started are hit.
    A worker that outlives the server (one restarted as the server went down, or one stuck in Celery's warm
    shutdown) would otherwise linger after the tests.
    """
    process.terminate()
    try:
        process.wait(timeout=20)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait()
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


@contextlib.contextmanager
def running_server(data_dir: Path, extra_env: dict[str, str] | None = None) -> Iterator[str]:
    """`garmentdreamer serve` (the embedded product) on a free port, data in ``data_dir``; yields its base URL."""
    log_path = data_dir / "serve.log"
    port = free_port()
    env = {**os.environ, "GARMENTDREAMER_DATA_DIR": str(data_dir), **(extra_env or {})}
    exe = shutil.which("garmentdreamer", path=str(Path(sys.executable).parent))
    command = [exe] if exe else [sys.executable, "-m", "pipeline"]
    with log_path.open("w") as log:
        process = subprocess.Popen([*command, "serve", "--host", "127.0.0.1", "--port", str(port)], cwd=REPO,
                                   env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    url = f"http://127.0.0.1:{port}"
    try:
        _wait_until_serving(url, process, log_path, timeout_s=60)
        yield url
    finally:
        stop_serve(process)
