"""Unhandled errors: the client gets the error shape with its request id, the log gets the traceback.

An ASGI middleware inside RequestIdMiddleware rather than an exception handler: Starlette calls those from its
outermost layer, after the request's id has left the logging context, and re-raises so the server logs the
traceback a second time without the id.
"""

from __future__ import annotations

import logging

from starlette.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send

from api.request_id import current_request_id

log = logging.getLogger(__name__)


def internal_error_body(request_id: str) -> dict:
    message = f"internal server error; the server log has the details under request id {request_id}"
    return {"error": {"code": "internal_error", "message": message}}


class ServerErrorMiddleware:
    """Answers 500 in the error shape for an exception no route handled (unless the answer had already begun)."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        started = False

        async def watched(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, receive, watched)
        except Exception:
            log.exception("unhandled error answering %s %s", scope.get("method"), scope.get("path"))
            if started:  # too late for another answer: let the server drop the connection
                raise
            await JSONResponse(internal_error_body(current_request_id()), status_code=500)(scope, receive, send)
