"""A cap on request bodies: a larger one is refused with 413 before the app reads (or buffers) it."""

from __future__ import annotations

from fastapi import HTTPException
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send


from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True)
class PathLimit:
    """A larger cap for one route (an upload): its size, the setting that sets it, the request field it names."""

    max_bytes: int
    setting: str
    field: str


DEFAULT_SETTING = "GARMENTDREAMER_MAX_REQUEST_BYTES"


def too_large(max_bytes: int, got: str, setting: str = DEFAULT_SETTING, field: str = "body") -> dict:
    return {"code": "request_too_large", "field": field,
            "message": f"{field}: expected at most {max_bytes} bytes ({setting}), got {got}"}


class BodyLimitMiddleware:
    """Refuses a declared ``Content-Length`` over ``max_bytes`` at once, and a body that grows past it while it
    arrives (chunked, or a Content-Length that lied) as soon as it does."""

    def __init__(self, app: ASGIApp, max_bytes: int, larger: Mapping[str, PathLimit] | None = None) -> None:
        self.app, self.max_bytes = app, max_bytes
        self.larger = dict(larger or {})

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        limit = self.larger.get(scope.get("path", ""), PathLimit(self.max_bytes, DEFAULT_SETTING, "body"))
        declared = next((v for k, v in scope.get("headers", []) if k == b"content-length"), None)
        if declared is not None and declared.isdigit() and int(declared) > limit.max_bytes:
            response = JSONResponse({"error": too_large(limit.max_bytes, f"{int(declared)}", limit.setting,
                                                        limit.field)}, status_code=413,
                                    headers={"Connection": "close"})
            await response(scope, receive, send)
            return
        received = 0

        async def counted() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > limit.max_bytes:
                    # raised inside the app's body read: its HTTP error handler answers with the error shape
                    raise HTTPException(status_code=413, detail=too_large(limit.max_bytes, "more", limit.setting,
                                                                          limit.field),
                                        headers={"Connection": "close"})
            return message

        await self.app(scope, counted, send)
