"""A cap on request bodies: a larger one is refused with 413 before the app reads (or buffers) it."""

from __future__ import annotations

from fastapi import HTTPException
from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send


def too_large(max_bytes: int, got: str) -> dict:
    return {"code": "request_too_large", "field": "body",
            "message": f"body: expected at most {max_bytes} bytes (GARMENTDREAMER_MAX_REQUEST_BYTES), got {got}"}


class BodyLimitMiddleware:
    """Refuses a declared ``Content-Length`` over ``max_bytes`` at once, and a body that grows past it while it
    arrives (chunked, or a Content-Length that lied) as soon as it does."""

    def __init__(self, app: ASGIApp, max_bytes: int) -> None:
        self.app, self.max_bytes = app, max_bytes

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        declared = next((v for k, v in scope.get("headers", []) if k == b"content-length"), None)
        if declared is not None and declared.isdigit() and int(declared) > self.max_bytes:
            response = JSONResponse({"error": too_large(self.max_bytes, f"{int(declared)}")}, status_code=413,
                                    headers={"Connection": "close"})
            await response(scope, receive, send)
            return
        received = 0

        async def counted() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    # raised inside the app's body read: its HTTP error handler answers with the error shape
                    raise HTTPException(status_code=413, detail=too_large(self.max_bytes, "more"),
                                        headers={"Connection": "close"})
            return message

        await self.app(scope, counted, send)
