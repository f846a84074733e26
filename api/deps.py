"""Dependencies of the routes: settings, database session, the caller's identity and the rate limit."""

from __future__ import annotations

import hmac
from collections.abc import Iterator
from typing import Annotated

from fastapi import Depends, HTTPException, Request
from fastapi.security import HTTPAuthorizationCredentials, HTTPBearer
from sqlalchemy.orm import Session

from api.ratelimit import RedisWindows, TokenBuckets, retry_after_header
from worker.db import session_scope
from worker.jobs import owner_of
from worker.settings import Settings
from worker.store import ArtifactStore

_bearer = HTTPBearer(auto_error=False)


def get_settings(request: Request) -> Settings:
    return request.app.state.settings


def get_store(request: Request) -> ArtifactStore:
    return request.app.state.store


def get_session(settings: Annotated[Settings, Depends(get_settings)]) -> Iterator[Session]:
    with session_scope(settings.resolved_database_url()) as session:
        yield session


def get_owner(
    request: Request,
    settings: Annotated[Settings, Depends(get_settings)],
    credentials: Annotated[HTTPAuthorizationCredentials | None, Depends(_bearer)],
) -> str:
    """The caller's owner id (sha256 of its key); without configured keys everyone is ``anonymous``."""
    keys = settings.api_key_list()
    if not keys:
        return owner_of(None)
    given = credentials.credentials if credentials else ""
    if not any(hmac.compare_digest(given.encode(), key.encode()) for key in keys):
        raise HTTPException(
            status_code=401,
            detail={"code": "unauthorized", "message": "Authorization: expected 'Bearer <API key>'"},
            headers={"WWW-Authenticate": "Bearer"},
        )
    return owner_of(given)


def rate_limited_owner(request: Request, owner: Annotated[str, Depends(get_owner)]) -> str:
    """The caller, after spending one request from its rate budget (429 with Retry-After when empty)."""
    buckets: TokenBuckets | RedisWindows = request.app.state.rate_buckets
    wait_s = buckets.take(owner)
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
