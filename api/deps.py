"""Dependencies of the routes: settings, database session, the caller's identity and the rate limit."""

from __future__ import annotations

import hmac
import ipaddress
from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from api.ratelimit import RedisWindows, TokenBuckets, retry_after_header
from worker.db import session_scope
from worker.jobs import owner_of
from worker.settings import Settings
from worker.store import ArtifactStore

_bearer = HTTPBearer(auto_error=False)


# The dependencies that do no I/O are ``async def``: FastAPI runs a plain ``def`` dependency in its thread pool,
# one thread hop each, and a status read's four hops cost more than its (cached) body (BENCHMARKS.md, Service).


async def get_settings(request: Request) -> Settings:
    return request.app.state.settings


async def get_store(request: Request) -> ArtifactStore:
    return request.app.state.store


def get_session(settings: Annotated[Settings, Depends(get_settings)]) -> Iterator[Session]:
    with session_scope(settings.resolved_database_url()) as session:
        yield session


def is_local_client(request: Request) -> bool:
    """The peer is on this machine: a loopback address, or a Unix socket (no address at all).

    The address is the TCP peer's (or the proxy's client once uvicorn's ``--proxy-headers`` trusted it); a header
    the client sends itself never counts.
    """
    if request.client is None:
        return True
    try:
        return ipaddress.ip_address(request.client.host).is_loopback
    except ValueError:  # not an address (e.g. a test transport's name): not provably local
        return False


async def get_owner(
    request: Request,
    settings: Annotated[Settings, Depends(get_settings)],
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
) -> str:
    """The caller's owner id (sha256 of its key); without configured keys every local caller is ``anonymous``."""
    keys = settings.api_key_list()
    if not keys:
        if not settings.allow_anonymous and not is_local_client(request):
            raise HTTPException(
                status_code=403,
                detail={"code": "forbidden",
                        "message": "this server has no API keys and serves only loopback clients; set "
                                   "GARMENTDREAMER_API_KEYS (or GARMENTDREAMER_ALLOW_ANONYMOUS=true)"},
            )
        return owner_of(None)
    given = credentials.credentials if credentials else ""
    if not any(hmac.compare_digest(given.encode(), key.encode()) for key in keys):
        raise HTTPException(
            status_code=401,
            detail={"code": "unauthorized", "message": "Authorization: expected 'Bearer <API key>'"},
            headers={"WWW-Authenticate": "Bearer"},
        )
    return owner_of(given)


async def rate_limited_owner(request: Request, owner: Annotated[str, Depends(get_owner)]) -> str:
    """The caller, after spending one request from its rate budget (429 with Retry-After when empty)."""
    buckets: TokenBuckets | RedisWindows = request.app.state.rate_buckets
    # the in-process bucket is a few arithmetic operations; Redis is I/O, kept off the event loop
    wait_s = buckets.take(owner) if isinstance(buckets, TokenBuckets) else await run_in_threadpool(buckets.take, owner)
    if wait_s > 0:
        raise HTTPException(
            status_code=429,
            detail={"code": "rate_limited", "message": "too many requests for this API key; retry later"},
            headers=retry_after_header(wait_s),
        )
    return owner


SettingsDep = Annotated[Settings, Depends(get_settings)]
SessionDep = Annotated[Session, Depends(get_session)]
StoreDep = Annotated[ArtifactStore, Depends(get_store)]
OwnerDep = Annotated[str, Depends(rate_limited_owner)]
