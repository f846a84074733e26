"""What the OpenAPI document says about errors and non-JSON bodies, in one place for every route.

Each error answer has the shape ``{"error": {"code", "message", "field"?}}``; a 422 adds pydantic's ``detail`` list.
"""

from __future__ import annotations

from typing import Any

from api.schemas import ErrorBody, ValidationErrorBody

_ERRORS: dict[int, tuple[str, dict[str, Any]]] = {
    401: ("API keys are configured and the request has no valid `Authorization: Bearer <key>`",
          {"code": "unauthorized", "message": "Authorization: expected 'Bearer <API key>'"}),
    403: ("the server has no API keys and serves only loopback clients (see GARMENTDREAMER_ALLOW_ANONYMOUS)",
          {"code": "forbidden", "message": "this server has no API keys and serves only loopback clients"}),
    404: ("no such job for this key (another key's job reads as missing too)",
          {"code": "not_found", "message": "no such job"}),
    409: ("the Idempotency-Key was used before for a different request",
          {"code": "idempotency_key_reused", "field": "Idempotency-Key",
           "message": "Idempotency-Key: this key was used for a different request"}),
    410: ("the job was deleted or has expired: its record is kept, its artifacts are gone",
          {"code": "job_deleted", "message": "job 9f2c... was deleted; its artifacts are gone"}),
    413: ("the request body is larger than GARMENTDREAMER_MAX_REQUEST_BYTES",
          {"code": "request_too_large", "field": "body",
           "message": "body: expected at most 32768 bytes (GARMENTDREAMER_MAX_REQUEST_BYTES), got 40000"}),
    422: ("a value is not what was expected; `field` names it",
          {"code": "invalid_input", "field": "options.pose",
           "message": "options.pose: unknown bone 'tail'; bones are anny's, e.g. upperarm01.L, lowerleg01.R"}),
    429: ("too many requests for this key per minute, or too many queued + running jobs; see Retry-After",
          {"code": "rate_limited", "message": "too many requests for this API key; retry later"}),
    500: ("a server error; the server log has the details under the X-Request-ID",
          {"code": "internal_error", "message": "internal server error; the server log has the details under "
                                                "request id 4f0c9a"}),
    503: ("the job queue is unreachable; retry after Retry-After (the same Idempotency-Key is safe)",
          {"code": "broker_unavailable", "message": "the job queue is unreachable; retry later"}),
}
_RETRY_AFTER = {"Retry-After": {"description": "seconds to wait before retrying", "schema": {"type": "integer"}}}

CALLER_ERRORS = (401, 403, 413, 429, 500)
"""What any route that needs a caller may answer besides its own errors."""


def error_responses(*codes: int) -> dict[int | str, dict[str, Any]]:
    """FastAPI ``responses=`` entries for these error statuses, each with its body model and an example."""
    responses: dict[int | str, dict[str, Any]] = {}
    for code in codes:
        description, example = _ERRORS[code]
        body: dict[str, Any] = {"error": example}
        if code == 422:
            body["detail"] = [{"loc": ["body", *example["field"].split(".")], "msg": example["message"],
                               "type": "value_error"}]
        entry: dict[str, Any] = {"model": ValidationErrorBody if code == 422 else ErrorBody,
                                 "description": description,
                                 "content": {"application/json": {"example": body}}}
        if code in (429, 503):
            entry["headers"] = _RETRY_AFTER
        responses[code] = entry
    return responses


SSE_EXAMPLE = (
    'id: 1\nevent: state\ndata: {"type": "state", "job_id": "9f2c...", "state": "queued", "stage": "parse", '
    '"progress": 0.0, "error": null, "id": 1}\n\n'
    'id: 2\nevent: progress\ndata: {"type": "progress", "job_id": "9f2c...", "stage": "splats", '
    '"stage_progress": 0.25, "progress": 0.31, "message": "step 100/400", "id": 2}\n\n'
)

EVENT_STREAM_RESPONSE: dict[int | str, dict[str, Any]] = {
    200: {"description": "the job's events as Server-Sent Events (types and payloads: api/routes/events.py)",
          "content": {"text/event-stream": {"schema": {"type": "string"}, "example": SSE_EXAMPLE}}},
    204: {"description": "the job has ended and nothing is left to replay after Last-Event-ID"},
}

DOWNLOAD_RESPONSE: dict[int | str, dict[str, Any]] = {
    200: {"description": "the artifact's bytes (local store) with its own content type; ETag is its sha256",
          "content": {"*/*": {"schema": {"type": "string", "format": "binary"}}}},
    307: {"description": "a presigned S3 URL to download from (S3 store)"},
}
