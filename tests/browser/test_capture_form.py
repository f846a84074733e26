"""The form's capture upload: guidance "capture" reveals a file input, the job goes to POST /v1/jobs/capture with the
file, and a missing file is marked on its control. The job is canceled at once (its stages take minutes on CPU)."""

from __future__ import annotations

import sys
from pathlib import Path

import httpx

from tests.browser.test_drape_form import created_jobs, wait_for_choices  # noqa: F401  (a fixture and a helper)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "guidance"))

from garment_fixtures import skirt_tube  # noqa: E402


def _capture_file(folder: Path) -> Path:
    from pipeline.guidance.capture.synthetic import CaptureRecipe, pleated_skirt, synthetic_capture
    from pipeline.render.splat_ply import write_splat_ply

    verts, _, openings = skirt_tube()
    cloud, _ = synthetic_capture(pleated_skirt(verts, openings["waist"], openings["hem"]),
                                 CaptureRecipe(gaussians=2000, sh_degree=0))
    path = folder / "my-skirt.ply"
    write_splat_ply(path, cloud)
    return path


def test_capture_guidance_uploads_the_chosen_file(page, embedded_server, created_jobs, tmp_path):  # noqa: F811
    choices = wait_for_choices(page, embedded_server)
    assert "capture" in choices["guidance"]
    assert page.locator("#capture").is_hidden()
    page.locator("#prompt").fill("a red pleated skirt")
    page.locator("#guidance").select_option("capture")
    assert page.locator("#capture").is_visible()
    page.locator("#submit-button").click()  # no file yet: refused in the page, naming the control
    assert "capture: choose your splat file" in page.locator("#form-error").text_content()
    assert page.locator("#capture").get_attribute("aria-invalid") == "true"

    path = _capture_file(tmp_path)
    page.locator("#capture").set_input_files(str(path))
    with page.expect_request(lambda r: r.method == "POST" and r.url.endswith("/v1/jobs/capture")) as request_info:
        page.locator("#submit-button").click()
    page.wait_for_function("() => location.hash.startsWith('#/jobs/')")
    job_id = page.evaluate("() => decodeURIComponent(location.hash.slice('#/jobs/'.length))")
    created_jobs.append(job_id)
    httpx.post(f"{embedded_server}/v1/jobs/{job_id}/cancel")
    assert "multipart/form-data" in request_info.value.headers["content-type"]
    job = httpx.get(f"{embedded_server}/v1/jobs/{job_id}").json()
    assert job["options"] == {"guidance": "capture", "capture": "capture.ply"}
    page.locator("#guidance").select_option("embedded")
    assert page.locator("#capture").is_hidden()
    assert page.console.errors == []
