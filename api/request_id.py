"""Request ids: one per request (the client's ``X-Request-ID`` when it is sane, else a new one), sent back on every
response and written on every log line the request causes, so a user's report leads to the server's log lines."""

from __future__ import annotations

import logging
import re
import uuid
from contextvars import ContextVar

from starlette.datastructures import MutableHeaders
from starlette.types import ASGIApp, Message, Receive, Scope, Send

HEADER = "X-Request-ID"
NO_REQUEST = "-"
"""What log lines outside any request carry as their request id."""

# Letters, digits and a little punctuation, at most 128 characters: safe to echo in a header and a log line.
_SANE = re.compile(r"[A-Za-z0-9][A-Za-z0-9._:-]{0,127}")
_current: ContextVar[str] = ContextVar("request_id", default=NO_REQUEST)


def current_request_id() -> str:
    """The id of the request this code runs for (``-`` outside requests)."""
    return _current.get()


def accepted_or_new(given: str | None) -> str:
    """The client's id if it is sane, else a fresh one (a client may not inject text into our logs)."""
    if given and _SANE.fullmatch(given):
        return given
    return uuid.uuid4().hex


class RequestIdMiddleware:
    """Gives each HTTP request its id: as ``request.state.request_id``, in a context variable for logging, and on
    the response."""

    def __init__(self, app: ASGIApp) -> None:
        self.app = app

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        given = next((v.decode("latin-1") for k, v in scope.get("headers", []) if k == b"x-request-id"), None)
        request_id = accepted_or_new(given)
        scope.setdefault("state", {})["request_id"] = request_id

        async def send_with_id(message: Message) -> None:
            if message["type"] == "http.response.start":
                MutableHeaders(scope=message)[HEADER] = request_id
            await send(message)

        token = _current.set(request_id)
        try:
            await self.app(scope, receive, send_with_id)
        finally:
            _current.reset(token)


class RequestIdFormatter(logging.Formatter):
    """Another formatter's line with ``request_id=<id> `` in front (when the line belongs to a request)."""

    def __init__(self, inner: logging.Formatter) -> None:
        super().__init__()
        self.inner = inner

    def format(self, record: logging.LogRecord) -> str:
        text = self.inner.format(record)
        request_id = getattr(record, "request_id", NO_REQUEST)
        return text if request_id == NO_REQUEST else f"request_id={request_id} {text}"


_factory_installed = False
LOGGERS_TO_TAG = ("", "uvicorn", "uvicorn.error", "uvicorn.access")
"""Loggers whose handlers get the request id: the root (our own modules) and uvicorn's."""


def install_request_id_logging() -> None:
    """Every log record carries ``request_id``; the root's and uvicorn's handlers write it (idempotent)."""
    global _factory_installed
    if not _factory_installed:
        make_record = logging.getLogRecordFactory()

        def with_request_id(*args, **kwargs) -> logging.LogRecord:
            record = make_record(*args, **kwargs)
            record.request_id = _current.get()
            return record

        logging.setLogRecordFactory(with_request_id)
        _factory_installed = True
    root = logging.getLogger()
    if not root.handlers:  # uvicorn configures only its own loggers: ours would reach stderr without a format
        handler = logging.StreamHandler()
        handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
        root.addHandler(handler)
    for name in LOGGERS_TO_TAG:
        for handler in logging.getLogger(name).handlers:
            if not isinstance(handler.formatter, RequestIdFormatter):
                handler.setFormatter(RequestIdFormatter(handler.formatter or logging.Formatter()))

