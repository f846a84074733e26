"""A Server-Sent Events line parser (the WHATWG event-stream format), fed line by line."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class SseMessage:
    """``id``: the message's own ``id:`` field, None when it has none; ``last_event_id``: the stream's last event id
    as WHATWG defines it (carried over from earlier messages), what a reconnect sends back."""

    id: str | None
    event: str | None
    data: str
    last_event_id: str | None = None


@dataclass
class SseParser:
    """Collects ``id:``, ``event:`` and ``data:`` fields; a blank line completes a message."""

    _id: str | None = None
    _event: str | None = None
    _data: list[str] = field(default_factory=list)
    last_id: str | None = None

    def feed(self, line: str) -> SseMessage | None:
        line = line.rstrip("\r\n")
        if not line:
            if not self._data and self._event is None:
                return None
            if self._id is not None:
                self.last_id = self._id
            message = SseMessage(self._id, self._event, "\n".join(self._data), self.last_id)
            self._id, self._event, self._data = None, None, []
            return message
        if line.startswith(":"):
            return None  # comment / keep-alive ping
        name, _, value = line.partition(":")
        value = value[1:] if value.startswith(" ") else value
        if name == "data":
            self._data.append(value)
        elif name == "event":
            self._event = value
        elif name == "id" and "\0" not in value:
            self._id = value
        return None
