"""The job page shows the sewing pattern (pattern.svg) beside the 3D view and offers the four pattern files.

The page runs against the static server with /v1 answered here: a finished job whose files are the pattern writer's
real output, stored as the service stores artifacts (``jobs/<job id>/<stage>/<file>``, worker/store.py) and served
at the same URL paths (``/v1/jobs/<id>/artifacts/<stage>/<file>``). Every request the page makes is recorded: none
may leave the test's own server.
"""

from __future__ import annotations

import io
import json
import mimetypes
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from pipeline.pattern.export import PATTERN_FILES, write_pattern_files
from tests.pattern_export.hand_patterns import skirt

JOB_ID = "0f3c9a51-pattern-view"
CSS_PX_PER_MM = 96 / 25.4
CUT_FILL_RGB = np.array([0xF6, 0xE7, 0xEA])  # pipeline/pattern/export/svg.py: .seam fill (inside the stitch line)


@pytest.fixture(scope="module")
def job_folder(static_files_dir: Path) -> Path:
    folder = static_files_dir / "jobs" / JOB_ID / "template"
    write_pattern_files(skirt(), folder)
    return folder


def _fake_api(page, job_folder: Path) -> None:
    job = {"id": JOB_ID, "state": "succeeded", "prompt": "a pleated skirt", "progress": 1.0,
           "stages": [{"name": "template", "state": "succeeded", "seconds": 2.0}],
           "created_at": "2026-12-16T18:00:00Z", "finished_at": "2026-12-16T18:00:02Z"}
    items = [{"name": f"template/{name}", "file": name, "size_bytes": (job_folder / name).stat().st_size,
              "preview": False, "content_type": mimetypes.guess_type(name)[0] or "application/octet-stream"}
             for name in PATTERN_FILES]

    def answer(route):
        path = route.request.url.split("://", 1)[1].split("/", 1)[1].split("?", 1)[0]
        prefix = f"v1/jobs/{JOB_ID}"
        if path == "v1/choices":
            return route.fulfill(json={"presets": ["draft", "standard", "high"], "default_preset": "draft",
                                       "until_stages": ["template", "export"], "guidance": ["embedded"],
                                       "motions": ["rest", "walk"]})
        if path == "v1/jobs":
            return route.fulfill(json={"items": [job]})
        if path == prefix:
            return route.fulfill(json=job)
        if path == f"{prefix}/events":
            return route.fulfill(status=204)
        if path == f"{prefix}/artifacts":
            return route.fulfill(json={"items": items})
        if path.startswith(f"{prefix}/artifacts/"):
            name = path.removeprefix(f"{prefix}/artifacts/")
            file = job_folder.parent / name if "/" in name else job_folder / name
            if not file.is_file():
                return route.fulfill(status=404, json={"detail": f"no artifact {name!r}"})
            return route.fulfill(body=file.read_bytes(), content_type=mimetypes.guess_type(file.name)[0]
                                 or "application/octet-stream")
        return route.fulfill(status=404, json={"detail": f"unexpected {path}"})

    page.route("**/v1/**", answer)


@pytest.fixture
def pattern_page(page, static_server, job_folder, artifact_dir):
    requests: list[str] = []
    page.on("request", lambda request: requests.append(request.url))
    _fake_api(page, job_folder)
    page.goto(f"{static_server}/#/jobs/{JOB_ID}")
    page.wait_for_function("() => document.getElementById('pattern-view').dataset.state === 'ready'")
    page.requests = requests
    yield page
    page.screenshot(path=str(artifact_dir / "web-pattern-view.png"), full_page=True)
    assert page.console.errors == []


def test_pattern_svg_is_shown_beside_the_viewer_at_its_own_scale(pattern_page, job_folder):
    page = pattern_page
    image = page.locator("#pattern-image")
    assert image.is_visible()
    natural = page.evaluate("() => { const i = document.getElementById('pattern-image'); "
                            "return [i.naturalWidth, i.naturalHeight]; }")
    root = ET.parse(job_folder / "pattern.svg").getroot()
    width_mm, height_mm = float(root.get("width")[:-2]), float(root.get("height")[:-2])
    # The browser reads the SVG's own size in millimetres: 96 CSS px per inch.
    assert abs(natural[0] - width_mm * CSS_PX_PER_MM) <= 1 and abs(natural[1] - height_mm * CSS_PX_PER_MM) <= 1
    # Beside the 3D viewer on a wide page: same row, to its right.
    viewer, pattern = page.locator("#viewer").bounding_box(), page.locator("#pattern-view").bounding_box()
    assert pattern["x"] >= viewer["x"] + viewer["width"] and pattern["y"] < viewer["y"] + viewer["height"]
    # What is drawn: the panels' fill covers a good share of the image, and their cut lines are dark.
    rgb = np.asarray(Image.open(io.BytesIO(image.screenshot())).convert("RGB")).astype(int)
    fill = (np.abs(rgb - CUT_FILL_RGB).sum(axis=-1) < 12).mean()
    dark = (rgb.sum(axis=-1) < 300).mean()
    assert 0.2 < fill < 0.9 and dark > 0.002, (fill, dark)


def test_no_request_leaves_the_page_server(pattern_page, static_server):
    outside = [u for u in pattern_page.requests if not (u.startswith(static_server + "/") or
                                                       u.startswith(("blob:", "data:")))]
    assert outside == []
    assert f"{static_server}/v1/jobs/{JOB_ID}/artifacts/template/pattern.svg" in pattern_page.requests


def test_the_four_pattern_files_download_as_stored(pattern_page, job_folder, tmp_path):
    page = pattern_page
    buttons = page.locator("#pattern-downloads button")
    assert [buttons.nth(i).get_attribute("data-file") for i in range(buttons.count())] == [
        "pattern.svg", "pattern.pdf", "pattern.dxf", "pattern.json"]
    for i in range(buttons.count()):
        name = buttons.nth(i).get_attribute("data-file")
        with page.expect_download() as info:
            buttons.nth(i).click()
        download = info.value
        assert download.suggested_filename == name
        saved = tmp_path / name
        download.save_as(saved)
        assert saved.read_bytes() == (job_folder / name).read_bytes(), name
    assert json.loads((tmp_path / "pattern.json").read_text())["properties"]["units_in_meter"] == 100


def test_a_job_without_a_pattern_keeps_the_section_hidden(page, static_server, job_folder):
    """The same page for a job whose files hold no pattern: no pattern section, the viewer keeps the full width."""
    _fake_api(page, job_folder)
    # Registered later, so it answers the listing before the fake API does (Playwright tries the newest route first).
    page.route("**/v1/jobs/*/artifacts", lambda route: route.fulfill(json={"items": [
        {"name": "template/template.ply", "file": "template.ply", "size_bytes": 4, "preview": False}]}))
    page.goto(f"{static_server}/#/jobs/{JOB_ID}")
    page.wait_for_function("() => !document.getElementById('result-block').hidden")
    page.wait_for_function("() => document.getElementById('download-note').textContent.includes('Not made')")
    assert page.locator("#pattern-view").is_hidden()
    assert page.console.errors == []
