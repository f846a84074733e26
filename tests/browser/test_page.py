"""The whole page against `garmentdreamer serve`: submit with the keyboard, follow the stages, view and download.

Jobs stop after the template stage (options.until, the form's "Stop after stage"), so the exports follow at once and
the suite stays within its time budget; the stream, viewer and downloads are the same for a full run.
"""

from __future__ import annotations

import hashlib
import io
import zipfile

import httpx
import numpy as np
import pygltflib
import pytest
from PIL import Image

JOB_TIMEOUT_MS = 150_000
BACKGROUND_RGB = np.array([0xE9, 0xEC, 0xF1])

# Samples the job view at every DOM change, so a stage that lasts 50 ms is still seen running.
SAMPLER_JS = """() => {
    window.__samples = [];
    const sample = () => window.__samples.push({
        state: document.getElementById('job-state').dataset.state,
        overall: document.getElementById('overall-progress').value,
        rows: [...document.querySelectorAll('#stage-list li')].map((li) => [li.dataset.stage, li.dataset.status]),
    });
    new MutationObserver(sample).observe(document.getElementById('job-view'),
        { subtree: true, childList: true, attributes: true, characterData: true });
}"""


def wait_for_state(page, states: tuple[str, ...]) -> str:
    page.wait_for_function(
        "(states) => states.includes(document.getElementById('job-state').dataset.state)",
        arg=list(states),
        timeout=JOB_TIMEOUT_MS,
    )
    return page.locator("#job-state").get_attribute("data-state")


def submit_by_api(url: str, prompt: str) -> str:
    """A job stopping after the template stage, sent straight to the API; returns its id."""
    response = httpx.post(f"{url}/v1/jobs", json={"prompt": prompt, "options": {"until": "template"}})
    assert response.status_code == 202, response.text
    return response.json()["id"]


def job_id_of(page) -> str:
    page.wait_for_function("() => location.hash.startsWith('#/jobs/')")
    return page.evaluate("() => decodeURIComponent(location.hash.slice('#/jobs/'.length))")


def submit_with_keyboard(page, prompt: str, seed: int, until: str) -> str:
    """Fill and send the form with keys only (Tab order: prompt, preset, seed, stage, guidance, drape); returns the
    new job's id."""
    page.locator("#prompt").focus()
    page.keyboard.type(prompt)
    page.keyboard.press("Tab")
    page.keyboard.press("Tab")
    page.keyboard.type(str(seed))
    page.keyboard.press("Tab")
    # On a focused, closed <select> the arrow keys step through the options.
    while page.locator("#until").input_value() != until:
        before = page.locator("#until").input_value()
        page.keyboard.press("ArrowDown")
        assert page.locator("#until").input_value() != before, f"no stage option {until!r}"
    for control in ("guidance", "drape", "submit-button"):  # left as they are: embedded guidance, no drape
        page.keyboard.press("Tab")
        assert page.evaluate("() => document.activeElement.id") == control
    page.keyboard.press("Enter")
    return job_id_of(page)


@pytest.fixture(scope="module")
def finished_job(browser_context, embedded_server, artifact_dir):
    """One job made through the page; the tests below look at what it left on screen and on the server."""
    page = browser_context.new_page()
    page.console_errors = []
    page.on("console", lambda m: page.console_errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page.console_errors.append(f"uncaught: {e}"))
    page.goto(f"{embedded_server}/")
    page.evaluate(SAMPLER_JS)
    job_id = submit_with_keyboard(page, "a red t-shirt", seed=3, until="template")
    assert page.evaluate("() => document.activeElement.id") == "job-view", "focus moves to the job view"
    final = wait_for_state(page, ("succeeded", "failed", "canceled"))
    error_text = page.locator("#job-error-text").text_content()
    assert final == "succeeded", f"the job ended {final}: {error_text}"
    page.wait_for_selector("#viewer[data-state='ready']", timeout=60_000)
    page.screenshot(path=str(artifact_dir / "web-finished-job.png"), full_page=True)
    yield {"page": page, "job_id": job_id, "url": embedded_server}
    page.close()


def test_progress_advances_through_the_stages(finished_job):
    page = finished_job["page"]
    samples = page.evaluate("() => window.__samples")
    job = httpx.get(f"{finished_job['url']}/v1/jobs/{finished_job['job_id']}").json()
    planned = [s["name"] for s in job["stages"]]
    assert planned[:2] == ["parse", "template"] and planned[-1] == "export"

    overall = [s["overall"] for s in samples]
    assert overall == sorted(overall), "the overall bar moved backwards"
    assert overall[-1] == 1.0
    assert len(set(overall)) >= len(planned), f"overall took only {sorted(set(overall))}"

    # Stages were seen running in plan order, every stage that lasted long enough to be sampled among them (parse
    # takes about a millisecond on a quiet machine, so the page may never paint it running), and all ended done.
    first_running = {}
    for i, sample in enumerate(samples):
        for stage, status in sample["rows"]:
            if status == "running":
                first_running.setdefault(stage, i)
    seen_in_order = sorted(first_running, key=first_running.get)
    assert seen_in_order == [name for name in planned if name in first_running]
    slow = [s["name"] for s in job["stages"] if (s["seconds"] or 0.0) >= 0.5]
    assert slow and set(slow) <= set(first_running), f"seen running: {seen_in_order}; stages over 0.5 s: {slow}"
    assert samples[-1]["rows"] == [[name, "done"] for name in planned]
    assert [s["state"] for s in samples if s["state"]][-1] == "succeeded"
    assert page.locator("#job-eta").text_content() == "done"


def test_viewer_draws_the_garment(finished_job):
    page = finished_job["page"]
    png = page.locator("#viewer-canvas").screenshot()
    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int32)
    drawn = np.abs(rgb - BACKGROUND_RGB).sum(axis=-1) > 24
    assert drawn.mean() > 0.03, f"only {drawn.mean():.2%} of the canvas differs from the background"
    assert int(page.locator("#viewer").get_attribute("data-openings")) >= 1
    # Toggles follow what the job made: no drape here, so neither body nor motion; wireframe always.
    assert page.locator("#toggle-body").is_disabled() and page.locator("#toggle-motion").is_disabled()
    assert page.locator("#toggle-wireframe").is_enabled()


def test_glb_download_parses_and_matches_the_server(finished_job, tmp_path):
    page = finished_job["page"]
    with page.expect_download() as download_info:
        page.click("#download-glb")
    download = download_info.value
    assert download.suggested_filename == "garment.glb"
    path = tmp_path / "garment.glb"
    download.save_as(path)
    gltf = pygltflib.GLTF2().load(str(path))
    positions = gltf.accessors[gltf.meshes[0].primitives[0].attributes.POSITION]
    assert positions.count == int(page.locator("#viewer").get_attribute("data-vertices"))
    served = httpx.get(f"{finished_job['url']}/v1/jobs/{finished_job['job_id']}/artifacts/garment.glb").content
    assert hashlib.sha256(path.read_bytes()).digest() == hashlib.sha256(served).digest()


def test_obj_zip_download_holds_obj_and_mtl(finished_job, tmp_path):
    page = finished_job["page"]
    with page.expect_download() as download_info:
        page.click("#download-obj")
    path = tmp_path / "garment-obj.zip"
    download_info.value.save_as(path)
    archive = zipfile.ZipFile(path)
    assert archive.testzip() is None
    assert {"garment.obj", "garment.mtl"} <= set(archive.namelist())
    obj = archive.read("garment.obj").decode()
    assert "mtllib garment.mtl" in obj and obj.count("\nf ") > 100


def test_reload_resumes_the_job_view(finished_job):
    page = finished_job["page"]
    before = page.evaluate("() => [...document.querySelectorAll('#stage-list li')].map((li) => li.dataset.status)")
    page.add_init_script(f"document.addEventListener('DOMContentLoaded', {SAMPLER_JS});")  # in the new document
    page.reload()
    assert wait_for_state(page, ("succeeded",)) == "succeeded"
    page.wait_for_selector("#viewer[data-state='ready']", timeout=60_000)
    after = page.evaluate("() => [...document.querySelectorAll('#stage-list li')].map((li) => li.dataset.status)")
    assert after == before
    # The stream replays from its start; the view must not flicker back through queued / running meanwhile.
    samples = page.evaluate("() => window.__samples")
    assert {s["state"] for s in samples} <= {"", "succeeded"}, sorted({s["state"] for s in samples})
    assert {status for s in samples for _, status in s["rows"]} <= {"done"}
    assert page.evaluate("() => document.getElementById('overall-progress').value") == 1.0
    # The replayed preview event and the final preview.png are one figure, not two.
    page.wait_for_function("() => document.querySelector('#previews img')?.naturalWidth > 0")
    captions = page.eval_on_selector_all("#previews figcaption", "(fs) => fs.map((f) => f.textContent)")
    assert captions.count("export: preview.png") == 1, captions
    assert page.console_errors == []


FOLLOW_JS = """async ([jobId, lastEventId]) => {
    const { followEvents } = await import('/js/sse.js');
    return await new Promise((resolve) => {
        const ids = [];
        followEvents(`/v1/jobs/${jobId}/events`, { lastEventId, retryMs: 100,
            onEvent: (e) => ids.push(e.id), onEnd: () => resolve({ ids, end: true }),
            onError: (err) => resolve({ ids, error: String(err) }) });
    });
}"""


def test_stream_resumes_after_last_event_id(finished_job):
    page = finished_job["page"]
    everything = page.evaluate(FOLLOW_JS, [finished_job["job_id"], ""])
    assert everything["end"] and len(everything["ids"]) > 6
    ids = [int(i) for i in everything["ids"]]
    assert ids == sorted(ids)
    resumed = page.evaluate(FOLLOW_JS, [finished_job["job_id"], str(ids[3])])
    assert [int(i) for i in resumed["ids"]] == ids[4:]


def test_stream_reconnects_after_a_dropped_connection(page, embedded_server, finished_job):
    page.goto(f"{embedded_server}/")
    dropped = []

    def drop_first(route):
        if not dropped:
            dropped.append(route.request.url)
            route.abort("connectionreset")
        else:
            route.continue_()

    page.route("**/events*", drop_first)
    result = page.evaluate(FOLLOW_JS, [finished_job["job_id"], ""])
    assert dropped, "the first connection was not dropped"
    assert result.get("end") and len(result["ids"]) > 6, result
    # The browser logs the dropped request itself; nothing else may be in the console.
    assert [e for e in page.console.errors if "ERR_CONNECTION_RESET" not in e] == []


def test_reload_mid_job_follows_it_to_the_end(page, embedded_server):
    job_id = submit_by_api(embedded_server, "a white tank top")
    page.goto(f"{embedded_server}/#/jobs/{job_id}")
    wait_for_state(page, ("running", "succeeded"))
    page.reload()
    page.evaluate(SAMPLER_JS)
    assert wait_for_state(page, ("succeeded", "failed", "canceled")) == "succeeded"
    statuses = page.evaluate("() => [...document.querySelectorAll('#stage-list li')].map((li) => li.dataset.status)")
    assert statuses and set(statuses) == {"done"}
    overall = [s["overall"] for s in page.evaluate("() => window.__samples")]
    assert overall == sorted(overall) and overall[-1] == 1.0
    page.wait_for_selector("#viewer[data-state='ready']", timeout=60_000)
    assert page.console.errors == []


def test_failed_job_shows_its_error(page, embedded_server):
    page.goto(f"{embedded_server}/")
    page.fill("#prompt", "a red handbag")  # refused by the lexicon itself, no model to load
    page.click("#submit-button")
    job_id_of(page)
    assert wait_for_state(page, ("succeeded", "failed", "canceled")) == "failed"
    error = page.locator("#job-error")
    assert error.is_visible()
    text = page.locator("#job-error-text").text_content()
    assert "handbag" in text and "not a garment" in text and "(stage parse)" in text, text
    assert page.locator("#stage-list li[data-stage='parse']").get_attribute("data-status") == "failed"
    assert page.locator("#result-block").is_hidden()
    assert page.console.errors == []


def test_empty_prompt_is_refused_in_the_form(page, embedded_server):
    page.goto(f"{embedded_server}/")
    jobs_before = len(httpx.get(f"{embedded_server}/v1/jobs").json()["items"])
    page.click("#submit-button")
    assert page.locator("#form-error").is_visible()
    assert page.locator("#form-error").text_content().startswith("prompt:")
    assert page.evaluate("() => document.activeElement.id") == "prompt"
    page.fill("#prompt", "a blue skirt")
    page.fill("#seed", "-4")
    page.click("#submit-button")
    assert page.locator("#form-error").text_content().startswith("seed:")
    assert len(httpx.get(f"{embedded_server}/v1/jobs").json()["items"]) == jobs_before
    assert page.console.errors == []


def test_cancel_button_cancels_a_queued_job(page, embedded_server):
    # The embedded worker runs one job at a time: the second job waits in the queue while the first runs.
    submit_by_api(embedded_server, "a green hoodie")
    second = submit_by_api(embedded_server, "black shorts")
    page.goto(f"{embedded_server}/#/jobs/{second}")
    page.locator("#cancel-button").click()
    assert wait_for_state(page, ("succeeded", "failed", "canceled")) == "canceled"
    assert page.locator("#job-error h3").text_content() == "The job was canceled"
    assert page.locator("#cancel-button").is_hidden()
    assert page.console.errors == []


def test_form_offers_the_servers_choices(page, embedded_server):
    choices = httpx.get(f"{embedded_server}/v1/choices").json()
    page.goto(f"{embedded_server}/")
    page.wait_for_function(
        "(n) => document.querySelectorAll('#until option').length === n", arg=len(choices["until_stages"]) + 1
    )
    values = lambda sel: page.eval_on_selector_all(f"{sel} option", "(os) => os.map((o) => o.value)")  # noqa: E731
    assert values("#preset") == choices["presets"]
    assert values("#until") == ["", *choices["until_stages"]]
    assert page.locator("#preset").input_value() == choices["default_preset"]
    assert page.console.errors == []


def test_phone_width_has_no_sideways_scroll(page, embedded_server, artifact_dir):
    submit_by_api(embedded_server, "a red t-shirt")  # any job: the garment the other tests share
    page.set_viewport_size({"width": 390, "height": 844})
    page.goto(f"{embedded_server}/")
    page.wait_for_function("() => document.querySelectorAll('#job-list li').length > 0")
    page.locator("#job-list a").first.click()
    page.wait_for_function("() => document.getElementById('job-state').dataset.state !== ''")
    widths = page.evaluate("() => [document.documentElement.scrollWidth, window.innerWidth]")
    assert widths[0] <= widths[1], f"page is {widths[0]} px wide in a {widths[1]} px window"
    for selector in ("#prompt", "#submit-button", "#overall-progress", "#job-list"):
        box = page.locator(selector).bounding_box()
        assert box["x"] >= 0 and box["x"] + box["width"] <= 390, (selector, box)
    page.screenshot(path=str(artifact_dir / "web-phone.png"), full_page=True)
    assert page.console.errors == []


SPLAT_GREEN_RGB = (40, 190, 60)
"""The test's Gaussians are green, a colour the red t-shirt of ``finished_job`` does not have."""


def _greenish(rgb: np.ndarray) -> np.ndarray:
    return (rgb[..., 1] > rgb[..., 0] + 60) & (rgb[..., 1] > rgb[..., 2] + 40)


def _canvas_rgb(page) -> np.ndarray:
    png = page.locator("#viewer-canvas").screenshot()
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int32)


def _splats_on_the_template(url: str, job_id: str, path) -> int:
    """Green Gaussians on the vertices of the job's own template.ply, written as .spz; returns their count."""
    import torch
    import trimesh

    from pipeline.render.gaussian_project import rgb_to_sh_dc
    from pipeline.render.splat_ply import SplatCloud
    from pipeline.render.spz import write_spz

    ply = httpx.get(f"{url}/v1/jobs/{job_id}/artifacts/template/template.ply").content
    mesh = trimesh.load(io.BytesIO(ply), file_type="ply", process=False)
    n = len(mesh.vertices)
    size_m = float(mesh.edges_unique_length.mean())
    colour = torch.tensor(SPLAT_GREEN_RGB, dtype=torch.float32) / 255
    write_spz(path, SplatCloud(means=torch.tensor(mesh.vertices, dtype=torch.float32),
                               quats=torch.tensor([[1.0, 0, 0, 0]]).repeat(n, 1),
                               scales=torch.full((n, 3), 0.6 * size_m), opacities=torch.full((n,), 0.95),
                               sh=rgb_to_sh_dc(colour.repeat(n, 1))[:, None, :]))
    return n


def test_page_shows_the_jobs_splats_beside_the_mesh_and_fetches_nothing_from_outside(
        browser_context, finished_job, tmp_path, artifact_dir):
    """The job view with a gaussians.spz among the job's files (added to the real listing by a route: the job itself
    stopped after the template, to keep the suite short): the mesh / splats / both choice, and every request."""
    url, job_id = finished_job["url"], finished_job["job_id"]
    spz = tmp_path / "gaussians.spz"
    count = _splats_on_the_template(url, job_id, spz)
    listing = f"{url}/v1/jobs/{job_id}/artifacts"

    def add_splats(route):
        response = route.fetch()
        body = response.json()
        body["items"].append({"name": "splats/gaussians.spz", "stage": "splats", "file": "gaussians.spz",
                              "size_bytes": spz.stat().st_size, "sha256": hashlib.sha256(spz.read_bytes()).hexdigest(),
                              "content_type": "application/octet-stream", "preview": False,
                              "created_at": "2026-01-01T00:00:00Z", "url": f"{listing}/splats/gaussians.spz"})
        route.fulfill(response=response, json=body)

    page = browser_context.new_page()
    errors, requests = [], []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("request", lambda request: requests.append(request.url))
    page.route(listing, add_splats)
    page.route(f"{listing}/splats/gaussians.spz",
               lambda route: route.fulfill(body=spz.read_bytes(), content_type="application/octet-stream"))
    try:
        page.goto(f"{url}/#/jobs/{job_id}")
        page.wait_for_selector("#viewer[data-state='ready']", timeout=60_000)
        assert page.locator("#viewer").get_attribute("data-splats") == str(count)
        assert page.locator("#display-mesh").is_checked() and page.locator("#display-splats").is_enabled()
        assert page.locator("#download-spz").is_enabled()
        assert "Gaussians" in page.locator("#viewer-info").text_content()
        page.uncheck("#toggle-openings")
        mesh = _canvas_rgb(page)
        mesh_mask = np.abs(mesh - BACKGROUND_RGB).sum(axis=-1) > 24
        assert mesh_mask.mean() > 0.03 and not _greenish(mesh).any()

        page.check("#display-splats")
        for _ in range(100):  # Spark sorts in a worker and draws on a later frame
            splats = _canvas_rgb(page)
            if _greenish(splats).sum() >= 0.5 * mesh_mask.sum():
                break
            page.wait_for_timeout(200)
        splat_mask = np.abs(splats - BACKGROUND_RGB).sum(axis=-1) > 24
        iou = (splat_mask & mesh_mask).sum() / (splat_mask | mesh_mask).sum()
        assert iou > 0.75, f"splats on the template's vertices cover the garment mesh's pixels: IoU {iou:.3f}"
        assert (_greenish(splats) == splat_mask).mean() > 0.97

        page.check("#display-both")
        page.wait_for_timeout(500)
        both = _canvas_rgb(page)
        assert _greenish(both).sum() > 100 and (np.abs(both - mesh).sum(axis=-1) < 30).sum() > 100
        page.screenshot(path=str(artifact_dir / "web-splats-both.png"), full_page=True)
    finally:
        page.close()
    assert errors == []
    origin = url.rstrip("/") + "/"
    outside = [u for u in requests if not u.startswith((origin, "data:", "blob:"))]
    assert outside == [], f"the page fetched from outside its server: {outside}"
    assert f"{origin}vendor/spark/spark.module.js" in requests
