"""The OpenAPI document says what the API answers (errors, the SSE stream, typed options with examples), and a
bounded schemathesis run against the live app finds no server error and no answer that breaks the document."""

from __future__ import annotations

import time

import pytest

from api.main import create_app
from tests.service.conftest import make_settings

JOB_ROUTES = ("/v1/jobs/{job_id}", "/v1/jobs/{job_id}/cancel", "/v1/jobs/{job_id}/events",
              "/v1/jobs/{job_id}/artifacts", "/v1/jobs/{job_id}/artifacts/{name}")


@pytest.fixture
def spec(embedded_settings) -> dict:
    return create_app(embedded_settings).openapi()


def _operations(spec: dict):
    for path, item in spec["paths"].items():
        for method, operation in item.items():
            yield path, method, operation


def test_submit_documents_every_error_it_can_answer(spec):
    responses = spec["paths"]["/v1/jobs"]["post"]["responses"]
    assert {"202", "401", "403", "409", "413", "422", "429", "500", "503"} <= set(responses)
    for code in ("401", "409", "413", "429", "503"):
        content = responses[code]["content"]["application/json"]
        assert content["schema"] == {"$ref": "#/components/schemas/ErrorBody"}
        assert content["example"]["error"]["code"]
    assert responses["422"]["content"]["application/json"]["schema"]["$ref"].endswith("/ValidationErrorBody")
    assert "Retry-After" in responses["429"]["headers"] and "Retry-After" in responses["503"]["headers"]


def test_every_v1_route_documents_auth_limits_and_its_errors(spec):
    for path, method, operation in _operations(spec):
        if not path.startswith("/v1/jobs"):
            continue
        codes = set(operation["responses"])
        assert {"401", "403", "413", "429", "500"} <= codes, (method, path)
        if path in JOB_ROUTES:
            assert "404" in codes, (method, path)
        for code in codes - {"200", "202", "204", "307"}:  # no FastAPI default shape that the app never sends
            schema = operation["responses"][code]["content"]["application/json"]["schema"]["$ref"]
            assert schema.endswith(("/ErrorBody", "/ValidationErrorBody")), (method, path, code)


def test_the_event_stream_and_downloads_have_their_media_types(spec):
    events = spec["paths"]["/v1/jobs/{job_id}/events"]["get"]["responses"]
    assert set(events["200"]["content"]) == {"text/event-stream"}
    assert "event: state" in events["200"]["content"]["text/event-stream"]["example"]
    assert "204" in events
    download = spec["paths"]["/v1/jobs/{job_id}/artifacts/{name}"]["get"]["responses"]
    assert "307" in download and download["200"]["content"]["*/*"]["schema"]["format"] == "binary"
    assert list(spec["paths"]["/metrics"]["get"]["responses"]["200"]["content"])[0].startswith("text/plain")


def test_options_are_typed_and_the_request_has_examples(spec):
    schemas = spec["components"]["schemas"]
    options = schemas["JobOptions"]["properties"]
    assert options["until"]["enum"][:2] == ["template", "splats"]
    pose = options["pose"]["anyOf"][0]
    assert pose["additionalProperties"]["minItems"] == pose["additionalProperties"]["maxItems"] == 3
    assert pose["maxProperties"] == 104 and options["pose"]["examples"]
    assert options["tightness"]["anyOf"][0] == {"type": "number", "minimum": 0.8, "maximum": 1.2}
    assert schemas["JobOptions"]["additionalProperties"] is False
    examples = schemas["JobCreate"]["examples"]
    assert any(e.get("options", {}).get("drape") for e in examples)


def test_schemathesis_finds_no_server_error_and_no_answer_outside_the_document(embedded_config, live_server):
    import schemathesis  # the test extra (pyproject.toml); imported here so the other tests run without it
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis.errors import Unsatisfiable
    from schemathesis.checks import not_a_server_error
    from schemathesis.specs.openapi.checks import (
        content_type_conformance,
        response_schema_conformance,
        status_code_conformance,
    )
    from schemathesis.generation import GenerationMode

    checks = [not_a_server_error, response_schema_conformance, status_code_conformance, content_type_conformance]
    config = {**embedded_config, "rate_limit_per_minute": 100_000, "max_request_bytes": 4096}
    deadline = time.monotonic() + 50
    with live_server(make_settings(config)) as server:
        schema = schemathesis.openapi.from_url(f"{server.url}/openapi.json")
        calls = 0
        for result in schema.get_all_operations():
            operation = result.ok()
            for mode in (GenerationMode.POSITIVE, GenerationMode.NEGATIVE):
                if time.monotonic() > deadline:
                    pytest.fail("the bounded run took longer than 50 s")

                @settings(max_examples=15, deadline=None, database=None, derandomize=True,
                          phases=[Phase.explicit, Phase.generate], suppress_health_check=list(HealthCheck))
                @given(case=operation.as_strategy(generation_mode=mode))
                def check(case) -> None:
                    nonlocal calls
                    response = case.call(base_url=server.url, timeout=10)
                    calls += 1
                    case.validate_response(response, checks=checks)

                try:
                    check()
                except Unsatisfiable:  # nothing to make invalid (an operation without parameters)
                    assert mode == GenerationMode.NEGATIVE and not operation.definition.raw.get("parameters"), \
                        operation.label
    assert calls >= 100  # it did run: 11 operations, two modes
