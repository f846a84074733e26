"""The one error the client raises for an unsuccessful answer."""

from __future__ import annotations

from typing import Any


class ApiError(Exception):
    """The service said no: ``status`` (HTTP), ``code`` and ``field`` from its error body, ``retry_after_s``."""

    def __init__(self, status: int, code: str, message: str, field: str | None = None,
                 retry_after_s: float | None = None) -> None:
        super().__init__(f"{status} {code}: {message}")
        self.status, self.code, self.message = status, code, message
        self.field, self.retry_after_s = field, retry_after_s

    @classmethod
    def from_response(cls, status: int, body: Any, headers: Any) -> "ApiError":
        error = body.get("error") if isinstance(body, dict) else None
        error = error if isinstance(error, dict) else {"code": "http_error", "message": str(body)[:500]}
        retry = headers.get("retry-after")
        return cls(status, str(error.get("code", "http_error")), str(error.get("message", "")), error.get("field"),
                   float(retry) if retry and retry.replace(".", "", 1).isdigit() else None)
