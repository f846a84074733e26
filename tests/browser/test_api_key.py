"""The page on a server that wants a Bearer key: it says so, and with the key entered everything works, the event
stream and the artifact fetches included (they carry the key in a header, which EventSource and <img> cannot)."""

from __future__ import annotations

import httpx
import pygltflib
import pytest

from tests.browser.conftest import running_server
from tests.browser.test_page import job_id_of, wait_for_state

API_KEY = "browser-test-key-1"


@pytest.fixture(scope="module")
def keyed_server(tmp_path_factory):
    with running_server(tmp_path_factory.mktemp("keyed-data"), {"GARMENTDREAMER_API_KEYS": API_KEY}) as url:
        yield url


def test_key_entered_in_the_page_opens_the_whole_flow(page, keyed_server, tmp_path):
    page.goto(f"{keyed_server}/")
    page.wait_for_function("() => document.getElementById('jobs-empty').textContent.includes('API key')")

    page.locator(".settings summary").click()
    page.fill("#api-key", API_KEY)
    page.keyboard.press("Enter")
    page.wait_for_function("() => document.getElementById('jobs-empty').textContent === 'No jobs yet.'")

    page.fill("#prompt", "a navy blue skirt")
    page.select_option("#until", "template")
    page.click("#submit-button")
    job_id = job_id_of(page)
    final = wait_for_state(page, ("succeeded", "failed", "canceled"))
    assert final == "succeeded", page.locator("#job-error-text").text_content()
    page.wait_for_selector("#viewer[data-state='ready']", timeout=60_000)
    page.wait_for_function("() => [...document.querySelectorAll('#previews img')].some((i) => i.naturalWidth > 0)")

    with page.expect_download() as download_info:
        page.click("#download-glb")
    path = tmp_path / "garment.glb"
    download_info.value.save_as(path)
    assert pygltflib.GLTF2().load(str(path)).meshes

    # The job is the key's: without it the API answers 401, with it the job is there.
    assert httpx.get(f"{keyed_server}/v1/jobs/{job_id}").status_code == 401
    headers = {"Authorization": f"Bearer {API_KEY}"}
    assert httpx.get(f"{keyed_server}/v1/jobs/{job_id}", headers=headers).json()["state"] == "succeeded"
    # Before the key was entered the page's own requests were refused; the browser logs those, nothing else.
    assert [e for e in page.console.errors if "401" not in e] == []
