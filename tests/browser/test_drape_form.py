"""The form's job options: guidance, and the drape controls (motion, body height) revealed by "Drape on a body".

No drape runs here (minutes on CPU): each job is read back from the API, then canceled.
"""

from __future__ import annotations

import httpx
import pytest

PHONE_WIDTH_PX = 390
MIN_LABEL_FONT_PX = 14.0


def wait_for_choices(page, url: str) -> dict:
    """Open the page and wait until its selects hold the server's choices; returns those choices."""
    choices = httpx.get(f"{url}/v1/choices").json()
    page.goto(f"{url}/")
    page.wait_for_function(
        "(n) => document.querySelectorAll('#guidance option').length === n", arg=len(choices["guidance"])
    )
    return choices


def option_values(page, selector: str) -> list[str]:
    return page.eval_on_selector_all(f"{selector} option", "(os) => os.map((o) => o.value)")


def focused_id(page) -> str:
    return page.evaluate("() => document.activeElement.id")


def test_form_offers_the_servers_guidance_and_motions(page, embedded_server):
    choices = wait_for_choices(page, embedded_server)
    assert option_values(page, "#guidance") == choices["guidance"]
    assert page.locator("#guidance").input_value() == choices["guidance"][0] == "embedded"
    # "pose" needs a pose the form cannot enter: every other motion is offered, walk (the API's default) selected.
    assert option_values(page, "#motion") == [m for m in choices["motions"] if m != "pose"]
    assert page.locator("#motion").input_value() == "walk"
    assert page.locator("#motion").is_hidden() and page.locator("#body-height").is_hidden()
    assert page.console.errors == []


@pytest.fixture
def created_jobs(embedded_server):
    """Ids of jobs a test made; canceled afterwards so no drape runs on the shared worker."""
    job_ids: list[str] = []
    yield job_ids
    for job_id in job_ids:
        httpx.post(f"{embedded_server}/v1/jobs/{job_id}/cancel")


def test_drape_controls_send_the_drape_options_with_the_keyboard(page, embedded_server, created_jobs):
    wait_for_choices(page, embedded_server)
    page.locator("#prompt").fill("a red pleated skirt")
    page.locator("#until").focus()
    page.keyboard.press("Tab")
    assert focused_id(page) == "guidance"
    page.keyboard.press("ArrowDown")
    assert page.locator("#guidance").input_value() == "diffusion"
    page.keyboard.press("Tab")
    assert focused_id(page) == "drape"
    page.keyboard.press("Space")
    assert page.locator("#drape").is_checked()
    assert page.locator("#drape").get_attribute("aria-expanded") == "true"
    page.keyboard.press("Tab")
    assert focused_id(page) == "motion" and page.locator("#motion").is_visible()
    page.keyboard.press("ArrowUp")  # walk -> arms_raised
    assert page.locator("#motion").input_value() == "arms_raised"
    page.keyboard.press("Tab")
    assert focused_id(page) == "body-height"
    for _ in range(4):  # four steps of 0.05 up from the average 0.5
        page.keyboard.press("ArrowRight")
    assert page.locator("#body-height-value").text_content() == "0.70"
    page.keyboard.press("Tab")
    assert focused_id(page) == "submit-button"
    with page.expect_request(lambda r: r.method == "POST" and r.url.endswith("/v1/jobs")) as request_info:
        page.keyboard.press("Enter")
    page.wait_for_function("() => location.hash.startsWith('#/jobs/')")
    job_id = page.evaluate("() => decodeURIComponent(location.hash.slice('#/jobs/'.length))")
    created_jobs.append(job_id)
    httpx.post(f"{embedded_server}/v1/jobs/{job_id}/cancel")

    expected = {"guidance": "diffusion", "drape": True, "motion": "arms_raised", "body": {"height": 0.7}}
    sent = request_info.value.post_data_json
    assert sent == {"prompt": "a red pleated skirt", "preset": "draft", "options": expected}
    job = httpx.get(f"{embedded_server}/v1/jobs/{job_id}").json()
    assert job["options"] == expected
    stages = [s["name"] for s in job["stages"]]
    assert stages.index("drape") == stages.index("export") - 1
    assert page.console.errors == []


def test_unchecking_drape_hides_its_controls_and_sends_no_drape(page, embedded_server, created_jobs):
    wait_for_choices(page, embedded_server)
    page.locator("#prompt").fill("a blue skirt")
    page.locator("#until").select_option("template")
    page.locator("#drape").check()
    page.locator("#motion").select_option("turn")
    page.locator("#drape").uncheck()
    assert page.locator("#motion").is_hidden() and page.locator("#body-height").is_hidden()
    page.locator("#drape").focus()
    page.keyboard.press("Tab")
    assert focused_id(page) == "submit-button", "hidden drape controls must leave the Tab order"
    with page.expect_request(lambda r: r.method == "POST" and r.url.endswith("/v1/jobs")) as request_info:
        page.keyboard.press("Enter")
    page.wait_for_function("() => location.hash.startsWith('#/jobs/')")
    job_id = page.evaluate("() => decodeURIComponent(location.hash.slice('#/jobs/'.length))")
    created_jobs.append(job_id)
    assert request_info.value.post_data_json["options"] == {"guidance": "embedded", "until": "template"}
    job = httpx.get(f"{embedded_server}/v1/jobs/{job_id}").json()
    assert "drape" not in [s["name"] for s in job["stages"]]
    assert page.console.errors == []


def test_drape_controls_are_readable_at_phone_width(page, embedded_server, artifact_dir):
    page.set_viewport_size({"width": PHONE_WIDTH_PX, "height": 844})
    wait_for_choices(page, embedded_server)
    page.locator("#drape").check()
    widths = page.evaluate("() => [document.documentElement.scrollWidth, window.innerWidth]")
    assert widths[0] <= widths[1], f"page is {widths[0]} px wide in a {widths[1]} px window"
    labels = page.eval_on_selector_all(
        "#job-form label",
        """(ls) => ls.map((l) => {
            const box = l.getBoundingClientRect();
            return { text: l.textContent.trim(), left: box.left, right: box.right,
                     clipped: l.scrollWidth > l.clientWidth + 1, font: parseFloat(getComputedStyle(l).fontSize) };
        })""",
    )
    texts = [label["text"] for label in labels]
    assert "Drape on a body" in texts and "Guidance" in texts and "Motion" in texts, texts
    for label in labels:
        assert 0 <= label["left"] and label["right"] <= PHONE_WIDTH_PX, label
        assert not label["clipped"] and label["font"] >= MIN_LABEL_FONT_PX, label
    for selector in ("#guidance", "#motion", "#body-height"):
        box = page.locator(selector).bounding_box()
        assert box["x"] >= 0 and box["x"] + box["width"] <= PHONE_WIDTH_PX, (selector, box)
    page.screenshot(path=str(artifact_dir / "web-drape-form-phone.png"), full_page=True)
    assert page.console.errors == []


def test_a_refused_drape_option_marks_its_control(page, embedded_server):
    # The slider cannot leave [0, 1], so the server's 422 is played by a route: the form must map the field path.
    def refuse_post(route):
        if route.request.method != "POST":
            route.continue_()
            return
        field = "options.body.height"
        error = {"code": "invalid_input", "message": f"{field}: expected 0..1", "field": field}
        route.fulfill(status=422, json={"error": error})

    wait_for_choices(page, embedded_server)
    page.route("**/v1/jobs", refuse_post)
    page.locator("#prompt").fill("a green skirt")
    page.locator("#drape").check()
    page.locator("#submit-button").click()
    page.wait_for_function("() => !document.getElementById('form-error').hidden")
    assert page.locator("#form-error").text_content() == "options.body.height: expected 0..1"
    assert page.locator("#body-height").get_attribute("aria-invalid") == "true"
    assert page.locator("#motion").get_attribute("aria-invalid") == "false"
    assert focused_id(page) == "body-height"
    assert page.evaluate("() => location.hash") in ("", "#/")
    # The browser logs the refused request itself; nothing else may be in the console.
    assert [e for e in page.console.errors if "422" not in e] == []
