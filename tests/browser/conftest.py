"""Browser-test fixtures: Debian's chromium driven by Playwright, a static server for web/, the embedded service.

Chromium is never downloaded: the tests launch /usr/bin/chromium (CI installs it with apt-get through
``make install-test``). When it is missing the tests fail, loudly, rather than skip.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Iterator
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

from tests.service.servers import running_server

REPO = Path(__file__).resolve().parents[2]
WEB_DIR = REPO / "web"
THREE_DIR = REPO / "node_modules" / "three"
SPARK_DIR = REPO / "node_modules" / "@sparkjsdev" / "spark" / "dist"
HARNESS = Path(__file__).with_name("harness.html")
ARTIFACT_DIR = REPO / "test-artifacts"
CHROMIUM = os.environ.get("GARMENTDREAMER_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    # WebGL on the CPU (SwiftShader): without this chromium warns that the automatic fallback is deprecated.
    "--enable-unsafe-swiftshader",
]


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if Path(str(item.fspath)).is_relative_to(Path(__file__).parent):
            item.add_marker(pytest.mark.browser)


@pytest.fixture(scope="session")
def browser_context(tmp_path_factory: pytest.TempPathFactory):
    """One chromium for the session, with a fresh user-data-dir; each test opens its own page."""
    if not Path(CHROMIUM).is_file():
        pytest.fail(f"{CHROMIUM} is missing: install Debian's chromium (make install-test does) to run tests/browser")
    if not (THREE_DIR / "build" / "three.module.js").is_file():
        pytest.fail("node_modules/three is missing: run `npm ci` (make install does)")
    if not (SPARK_DIR / "spark.module.js").is_file():
        pytest.fail("node_modules/@sparkjsdev/spark is missing: run `npm ci` (make install does)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")),
            executable_path=CHROMIUM,
            headless=True,
            args=CHROMIUM_FLAGS,
            accept_downloads=True,
            viewport={"width": 1280, "height": 900},
        )
        context.set_default_timeout(30_000)
        yield context
        context.close()


class ConsoleLog:
    """Console errors and uncaught exceptions of one page: a test ends by asserting there were none."""

    def __init__(self) -> None:
        self.errors: list[str] = []

    def attach(self, page) -> None:
        page.on("console", self._on_console)
        page.on("pageerror", lambda exc: self.errors.append(f"uncaught: {exc}"))

    def _on_console(self, msg) -> None:
        if msg.type == "error":
            self.errors.append(f"console.error: {msg.text}")


@pytest.fixture
def page(browser_context):
    """A fresh tab; its console errors are in ``page.console.errors``."""
    tab = browser_context.new_page()
    tab.console = ConsoleLog()
    tab.console.attach(tab)
    yield tab
    tab.close()


class _StaticHandler(SimpleHTTPRequestHandler):
    """Serves web/ at /, node_modules/three at /vendor/three/, Spark at /vendor/spark/ (as the app does) and the
    module-test harness."""

    files_dir: Path = WEB_DIR

    def translate_path(self, path: str) -> str:
        clean = path.split("?", 1)[0].split("#", 1)[0]
        if clean == "/__harness__.html":
            return str(HARNESS)
        if clean.startswith("/vendor/three/"):
            return str(THREE_DIR / clean.removeprefix("/vendor/three/"))
        if clean.startswith("/vendor/spark/"):
            return str(SPARK_DIR / clean.removeprefix("/vendor/spark/"))
        if clean.startswith("/__files__/"):
            return str(self.files_dir / clean.removeprefix("/__files__/"))
        return str(WEB_DIR / clean.lstrip("/"))

    def log_message(self, format: str, *args) -> None:  # noqa: A002 - the base class's name
        pass


@pytest.fixture(scope="session")
def static_files_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder served at /__files__/ by ``static_server``: tests put GLBs there."""
    return tmp_path_factory.mktemp("served-files")


@pytest.fixture(scope="session")
def static_server(static_files_dir: Path) -> Iterator[str]:
    """Base URL of a server for web/ alone (no API): the module and viewer tests run against it."""
    handler = type("Handler", (_StaticHandler,), {"files_dir": static_files_dir})
    handler.extensions_map = {**SimpleHTTPRequestHandler.extensions_map, ".js": "text/javascript"}
    server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}"
    server.shutdown()
    server.server_close()


@pytest.fixture(scope="session")
def embedded_server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """Base URL of `garmentdreamer serve` without API keys, data in a fresh GARMENTDREAMER_DATA_DIR; with local
    model folders (a model_index.json each) so the model plug-ins are offered (their stages are not run here)."""
    models = tmp_path_factory.mktemp("models")
    env = {}
    for name in ("GARMENTDREAMER_SD_MODEL_DIR", "GARMENTDREAMER_MARIGOLD_MODEL_DIR"):
        (models / name.lower()).mkdir()
        (models / name.lower() / "model_index.json").write_text("{}")
        env[name] = str(models / name.lower())
    with running_server(tmp_path_factory.mktemp("garmentdreamer-data"), env) as url:
        yield url


@pytest.fixture(scope="session")
def artifact_dir() -> Path:
    """test-artifacts/ (gitignored): screenshots CI keeps."""
    ARTIFACT_DIR.mkdir(exist_ok=True)
    return ARTIFACT_DIR
