"""``Client`` (blocking) and ``AsyncClient``: submit, get, list, cancel, delete, events, wait, download."""

from __future__ import annotations

import asyncio
import email.utils
import hashlib
import json
import os
import random
import time
import uuid
from collections.abc import AsyncIterator, Callable, Iterator
from pathlib import Path
from typing import Any

import httpx

from garmentdreamer_client.errors import ApiError
from garmentdreamer_client.models import Artifact, Event, Job, JobPage, event_from_sse
from garmentdreamer_client.sse import SseParser

DEFAULT_URL = "http://127.0.0.1:8000"
RECONNECT_DELAY_S = 1.0
STREAM_READ_TIMEOUT_S = 60.0
"""The server pings an open event stream every 15 s: a read this long without a byte means the connection died."""
DEFAULT_RETRIES = 3
"""Retries of a request answered 429 or 503 (the rate limit, the active-job limit, the queue being down)."""
RETRY_STATUSES = frozenset({429, 503})
BACKOFF_S = 0.5
"""First wait when the server says nothing of when to retry; doubled on each further retry."""
MAX_RETRY_WAIT_S = 30.0
ProgressFn = Callable[[Event], None]


def retry_wait_s(response: httpx.Response, attempt: int) -> float:
    """How long to wait before retry ``attempt`` (0-based): the server's ``Retry-After`` (seconds or an HTTP date)
    when it sent one, else exponential backoff with jitter (so many clients do not retry in step); at most 30 s."""
    header = response.headers.get("retry-after", "").strip()
    wait: float | None = None
    if header:
        try:
            wait = float(header)
        except ValueError:
            try:
                wait = email.utils.parsedate_to_datetime(header).timestamp() - time.time()
            except (TypeError, ValueError):
                wait = None
    if wait is None:
        wait = BACKOFF_S * 2**attempt * random.uniform(0.5, 1.0)
    return min(max(wait, 0.0), MAX_RETRY_WAIT_S)


def _deadline(timeout_s: float | None) -> float | None:
    return time.monotonic() + timeout_s if timeout_s is not None else None


def _stream_timeout(deadline: float | None) -> httpx.Timeout:
    """Reads of an event stream give control back by ``deadline`` even while the job is silent."""
    if deadline is None:
        return httpx.Timeout(30.0, read=STREAM_READ_TIMEOUT_S)
    left = max(deadline - time.monotonic(), 0.01)
    return httpx.Timeout(min(30.0, left), read=min(STREAM_READ_TIMEOUT_S, left))


def _check_deadline(deadline: float | None, job_id: str, timeout_s: float | None) -> None:
    if deadline is not None and time.monotonic() >= deadline:
        raise TimeoutError(f"job {job_id} did not end within {timeout_s} s")


def _submit_headers(idempotency_key: str | None) -> dict[str, str]:
    # Always a key: a retried submit (after a 503 or a dropped answer) then returns the one job, never a second
    return {"Idempotency-Key": idempotency_key or uuid.uuid4().hex}


def _download_target(dest: str | os.PathLike, name: str) -> tuple[Path, Path]:
    """The file to write and the temporary file beside it that the bytes land in until they are checked."""
    path = Path(dest)
    if path.is_dir():
        path = path / name.rsplit("/", 1)[-1]
    path.parent.mkdir(parents=True, exist_ok=True)
    return path, path.with_name(f".{path.name}.{uuid.uuid4().hex[:8]}.part")


def _headers(api_key: str | None) -> dict[str, str]:
    return {"Authorization": f"Bearer {api_key}"} if api_key else {}


def _submit_body(prompt: str, seed: int | None, preset: str | None, until: str | None,
                 options: dict[str, Any] | None, callback_url: str | None = None) -> dict[str, Any]:
    body: dict[str, Any] = {"prompt": prompt}
    if callback_url is not None:
        body["callback_url"] = callback_url
    if seed is not None:
        body["seed"] = seed
    if preset is not None:
        body["preset"] = preset
    merged = dict(options or {})
    if until is not None:
        merged["until"] = until
    if merged:
        body["options"] = merged
    return body


def _checked(response: httpx.Response) -> Any:
    if response.status_code >= 400:
        try:
            body = response.json()
        except ValueError:
            body = response.text
        raise ApiError.from_response(response.status_code, body, response.headers)
    return response.json() if response.content else None


def _list_params(state: str | None, limit: int, cursor: str | None) -> dict[str, Any]:
    params: dict[str, Any] = {"limit": limit}
    if state:
        params["state"] = state
    if cursor:
        params["cursor"] = cursor
    return params


def _page(data: dict[str, Any]) -> JobPage:
    return JobPage(items=[Job.from_json(item) for item in data["items"]], next_cursor=data.get("next_cursor"))


def _final_artifacts(items: list[Artifact]) -> list[Artifact]:
    """The newest artifact of each file name (metrics.json is rewritten by every stage), previews left out."""
    latest: dict[str, Artifact] = {}
    for artifact in items:
        if not artifact.preview:
            latest[artifact.file] = artifact
    return list(latest.values())


class _Verifier:
    def __init__(self, expected_sha256: str | None) -> None:
        self.expected = expected_sha256
        self.digest = hashlib.sha256()

    def update(self, chunk: bytes) -> None:
        self.digest.update(chunk)

    def check(self, name: str) -> None:
        if self.expected and self.digest.hexdigest() != self.expected:
            raise ApiError(200, "checksum_mismatch", f"{name}: downloaded bytes do not match the recorded sha256")

    def place(self, name: str, tmp: Path, path: Path) -> Path:
        """Move the checked bytes to ``path`` (atomically: a reader sees the old file or the new, whole one)."""
        self.check(name)
        os.replace(tmp, path)
        return path


class Client:
    """Blocking client. ``api_key`` may be None when the service runs without keys (embedded default)."""

    def __init__(self, base_url: str = DEFAULT_URL, api_key: str | None = None, timeout_s: float = 30.0,
                 transport: httpx.BaseTransport | None = None, retries: int = DEFAULT_RETRIES) -> None:
        self._http = httpx.Client(base_url=base_url.rstrip("/"), headers=_headers(api_key), timeout=timeout_s,
                                  transport=transport)
        self.retries = retries

    def _request(self, method: str, url: str, **kwargs: Any) -> httpx.Response:
        """One request, retried on 429 / 503 after the wait the server asks for (``retries`` times at most)."""
        for attempt in range(self.retries + 1):
            response = self._http.request(method, url, **kwargs)
            if response.status_code not in RETRY_STATUSES or attempt == self.retries:
                return response
            time.sleep(retry_wait_s(response, attempt))
        raise AssertionError("unreachable")

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._http.close()

    def submit(self, prompt: str, *, seed: int | None = None, preset: str | None = None, until: str | None = None,
               options: dict[str, Any] | None = None, idempotency_key: str | None = None,
               callback_url: str | None = None, capture: str | os.PathLike[str] | None = None) -> Job:
        """Queue a job; the same ``idempotency_key`` returns the same job (without one, each call makes its own key,
        so the call's own retries never queue a second job). ``callback_url`` gets the job's end POSTed, signed.

        With ``capture`` (a 3DGS ``.ply`` or ``.spz`` of the garment), the job is guided by it: the file is uploaded
        with the job (``POST /v1/jobs/capture``) and ``options.guidance`` is ``capture``.
        """
        if capture is not None:
            options = {**(options or {}), "guidance": "capture"}
        body = _submit_body(prompt, seed, preset, until, options, callback_url)
        headers = _submit_headers(idempotency_key)
        if capture is None:
            return Job.from_json(_checked(self._request("POST", "/v1/jobs", json=body, headers=headers)))
        payload = Path(capture).read_bytes()  # in memory, so that a retried request sends it again
        return Job.from_json(_checked(self._request(
            "POST", "/v1/jobs/capture", data={"job": json.dumps(body)},
            files={"capture": (Path(capture).name, payload, "application/octet-stream")}, headers=headers)))

    def get(self, job_id: str) -> Job:
        return Job.from_json(_checked(self._request("GET", f"/v1/jobs/{job_id}")))

    def list(self, *, state: str | None = None, limit: int = 20, cursor: str | None = None) -> JobPage:
        """One page of the caller's jobs, newest first; pass ``next_cursor`` for the next."""
        return _page(_checked(self._request("GET", "/v1/jobs", params=_list_params(state, limit, cursor))))

    def cancel(self, job_id: str) -> Job:
        return Job.from_json(_checked(self._request("POST", f"/v1/jobs/{job_id}/cancel")))

    def delete(self, job_id: str) -> None:
        """Remove the job's artifacts (a running job is canceled first); its record stays, as ``deleted``."""
        _checked(self._request("DELETE", f"/v1/jobs/{job_id}"))

    def artifacts(self, job_id: str) -> list[Artifact]:
        data = _checked(self._request("GET", f"/v1/jobs/{job_id}/artifacts"))
        return [Artifact.from_json(item) for item in data["items"]]

    def events(self, job_id: str, last_event_id: int | None = None, timeout_s: float | None = None) -> Iterator[Event]:
        """The job's events until it ends; a dropped connection resumes after the last event seen.

        With ``timeout_s``, raises TimeoutError once that long has passed, even while the job sends nothing.
        """
        last = last_event_id
        deadline = _deadline(timeout_s)
        while True:
            headers = {"Last-Event-ID": str(last)} if last is not None else {}
            try:
                with self._http.stream("GET", f"/v1/jobs/{job_id}/events", headers=headers,
                                       timeout=_stream_timeout(deadline)) as response:
                    if response.status_code == 204:
                        return
                    if response.status_code >= 400:
                        response.read()
                        _checked(response)
                    parser = SseParser()
                    for line in response.iter_lines():
                        _check_deadline(deadline, job_id, timeout_s)  # pings count: a silent stage still ends
                        message = parser.feed(line)
                        if message is None:
                            continue
                        event = event_from_sse(message.id, message.event, message.data)
                        if message.id is not None:  # a waiting event has no id of its own
                            last = event.id
                        yield event
                        if event.ends_job:
                            return
            except (httpx.TransportError, httpx.RemoteProtocolError):
                _check_deadline(deadline, job_id, timeout_s)
                time.sleep(RECONNECT_DELAY_S)

    def wait(self, job_id: str, on_progress: ProgressFn | None = None, timeout_s: float | None = None) -> Job:
        """Follow the job until it ends (calling ``on_progress`` with each event); returns the final job.

        ``timeout_s``: raise TimeoutError after that long, whether or not events arrive meanwhile.
        """
        for event in self.events(job_id, timeout_s=timeout_s):
            if on_progress is not None:
                on_progress(event)
        return self.get(job_id)

    def download(self, job_id: str, name: str, dest: str | os.PathLike, sha256: str | None = None) -> Path:
        """Write one artifact to ``dest`` (a file path, or a folder to put it in); checks ``sha256`` if given.

        The bytes land in a temporary file beside ``dest``, renamed over it only once they match: a failed or
        corrupt download leaves ``dest`` as it was.
        """
        path, tmp = _download_target(dest, name)
        verifier = _Verifier(sha256)
        try:
            with self._http.stream("GET", f"/v1/jobs/{job_id}/artifacts/{name}",
                                   follow_redirects=True) as response:
                if response.status_code >= 400:
                    response.read()
                    _checked(response)
                with tmp.open("wb") as handle:
                    for chunk in response.iter_bytes():
                        verifier.update(chunk)
                        handle.write(chunk)
            return verifier.place(name, tmp, path)
        finally:
            tmp.unlink(missing_ok=True)

    def download_all(self, job_id: str, dest_dir: str | os.PathLike) -> list[Path]:
        """Every final artifact of the job into ``dest_dir`` (by file name), each checked against its sha256."""
        folder = Path(dest_dir)
        folder.mkdir(parents=True, exist_ok=True)
        return [self.download(job_id, a.name, folder / a.file, a.sha256)
                for a in _final_artifacts(self.artifacts(job_id))]


class AsyncClient:
    """The same API as ``Client``, with ``async`` methods and an async ``events`` iterator."""

    def __init__(self, base_url: str = DEFAULT_URL, api_key: str | None = None, timeout_s: float = 30.0,
                 transport: httpx.AsyncBaseTransport | None = None, retries: int = DEFAULT_RETRIES) -> None:
        self._http = httpx.AsyncClient(base_url=base_url.rstrip("/"), headers=_headers(api_key), timeout=timeout_s,
                                       transport=transport)
        self.retries = retries

    async def _request(self, method: str, url: str, **kwargs: Any) -> httpx.Response:
        for attempt in range(self.retries + 1):
            response = await self._http.request(method, url, **kwargs)
            if response.status_code not in RETRY_STATUSES or attempt == self.retries:
                return response
            await asyncio.sleep(retry_wait_s(response, attempt))
        raise AssertionError("unreachable")

    async def __aenter__(self) -> "AsyncClient":
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.aclose()

    async def aclose(self) -> None:
        await self._http.aclose()

    async def submit(self, prompt: str, *, seed: int | None = None, preset: str | None = None,
                     until: str | None = None, options: dict[str, Any] | None = None,
                     idempotency_key: str | None = None, callback_url: str | None = None) -> Job:
        body = _submit_body(prompt, seed, preset, until, options, callback_url)
        response = await self._request("POST", "/v1/jobs", json=body,
                                       headers=_submit_headers(idempotency_key))
        return Job.from_json(_checked(response))

    async def get(self, job_id: str) -> Job:
        return Job.from_json(_checked(await self._request("GET", f"/v1/jobs/{job_id}")))

    async def list(self, *, state: str | None = None, limit: int = 20, cursor: str | None = None) -> JobPage:
        return _page(_checked(await self._request("GET", "/v1/jobs", params=_list_params(state, limit, cursor))))

    async def cancel(self, job_id: str) -> Job:
        return Job.from_json(_checked(await self._request("POST", f"/v1/jobs/{job_id}/cancel")))

    async def delete(self, job_id: str) -> None:
        _checked(await self._request("DELETE", f"/v1/jobs/{job_id}"))

    async def artifacts(self, job_id: str) -> list[Artifact]:
        data = _checked(await self._request("GET", f"/v1/jobs/{job_id}/artifacts"))
        return [Artifact.from_json(item) for item in data["items"]]

    async def events(self, job_id: str, last_event_id: int | None = None) -> AsyncIterator[Event]:
        last = last_event_id
        while True:
            headers = {"Last-Event-ID": str(last)} if last is not None else {}
            try:
                async with self._http.stream("GET", f"/v1/jobs/{job_id}/events", headers=headers,
                                             timeout=_stream_timeout(None)) as response:
                    if response.status_code == 204:
                        return
                    if response.status_code >= 400:
                        await response.aread()
                        _checked(response)
                    parser = SseParser()
                    async for line in response.aiter_lines():
                        message = parser.feed(line)
                        if message is None:
                            continue
                        event = event_from_sse(message.id, message.event, message.data)
                        if message.id is not None:  # a waiting event has no id of its own
                            last = event.id
                        yield event
                        if event.ends_job:
                            return
            except (httpx.TransportError, httpx.RemoteProtocolError):
                await asyncio.sleep(RECONNECT_DELAY_S)

    async def wait(self, job_id: str, on_progress: ProgressFn | None = None, timeout_s: float | None = None) -> Job:
        async def follow() -> None:
            async for event in self.events(job_id):
                if on_progress is not None:
                    on_progress(event)

        await asyncio.wait_for(follow(), timeout_s)
        return await self.get(job_id)

    async def download(self, job_id: str, name: str, dest: str | os.PathLike, sha256: str | None = None) -> Path:
        path, tmp = _download_target(dest, name)
        verifier = _Verifier(sha256)
        try:
            async with self._http.stream("GET", f"/v1/jobs/{job_id}/artifacts/{name}",
                                         follow_redirects=True) as response:
                if response.status_code >= 400:
                    await response.aread()
                    _checked(response)
                with tmp.open("wb") as handle:
                    async for chunk in response.aiter_bytes():
                        verifier.update(chunk)
                        handle.write(chunk)
            return verifier.place(name, tmp, path)
        finally:
            tmp.unlink(missing_ok=True)

    async def download_all(self, job_id: str, dest_dir: str | os.PathLike) -> list[Path]:
        folder = Path(dest_dir)
        folder.mkdir(parents=True, exist_ok=True)
        return [await self.download(job_id, a.name, folder / a.file, a.sha256)
                for a in _final_artifacts(await self.artifacts(job_id))]
