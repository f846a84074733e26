"""Artifact stores behind one interface: a local folder (embedded) and S3 (distributed).

Keys are ``jobs/<job id>/<stage>/<file>``. ``artifact_key`` is the only way a key is built, and it refuses any part
that could leave the job's prefix. Stores never replace an object silently: ``put_file`` with ``overwrite=False``
refuses an existing key.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from pipeline.errors import InvalidInput

from worker.settings import Settings

_PART = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]{0,199}$")
CHUNK_BYTES = 1 << 20


class StoreUnavailable(Exception):
    """The store could not be reached; worth retrying."""


class ArtifactExists(Exception):
    """A key that is already stored would be replaced."""


def check_part(value: str, field: str) -> str:
    """One path component of a key: letters, digits, ``_.-``, never ``..`` or a slash."""
    if not isinstance(value, str) or not _PART.match(value) or ".." in value:
        raise InvalidInput(f"{field}: expected a plain name (letters, digits, _ . -), got {value!r}", field=field)
    return value


def artifact_key(job_id: str, stage: str, file: str) -> str:
    """``jobs/<job_id>/<stage>/<file>``, each part checked so the key stays under the job's prefix."""
    return f"jobs/{check_part(job_id, 'job_id')}/{check_part(stage, 'stage')}/{check_part(file, 'file')}"


@dataclass(frozen=True)
class StoredObject:
    key: str
    size_bytes: int
    sha256: str


def file_digest(path: Path) -> StoredObject:
    digest = hashlib.sha256()
    size = 0
    with path.open("rb") as handle:
        while chunk := handle.read(CHUNK_BYTES):
            digest.update(chunk)
            size += len(chunk)
    return StoredObject(key="", size_bytes=size, sha256=digest.hexdigest())


class ArtifactStore(Protocol):
    def put_file(self, key: str, path: Path, *, overwrite: bool = False) -> StoredObject: ...
    def download(self, key: str, dest: Path) -> None: ...
    def iter_bytes(self, key: str) -> Iterator[bytes]: ...
    def exists(self, key: str) -> bool: ...
    def size(self, key: str) -> int: ...
    def presigned_url(self, key: str) -> str | None: ...
    def delete_prefix(self, prefix: str) -> int: ...
    def check(self) -> None: ...


def job_prefix(job_id: str) -> str:
    """``jobs/<job_id>/``: every object of one job (recorded or not) lies under it."""
    return f"jobs/{check_part(job_id, 'job_id')}/"


class LocalStore:
    """Objects as files under one root folder; writes land via a temp file and an atomic link."""

    def __init__(self, root: Path) -> None:
        self.root = root

    def _path(self, key: str) -> Path:
        path = (self.root / key).resolve()
        if self.root.resolve() not in path.parents:
            raise InvalidInput(f"key: {key!r} leaves the store", field="key")
        return path

    def put_file(self, key: str, path: Path, *, overwrite: bool = False) -> StoredObject:
        target = self._path(key)
        target.parent.mkdir(parents=True, exist_ok=True)
        digest = file_digest(path)
        fd, tmp_name = tempfile.mkstemp(dir=target.parent, prefix=".upload-")
        os.close(fd)
        try:
            shutil.copyfile(path, tmp_name)
            if overwrite:
                os.replace(tmp_name, target)
            else:
                try:
                    os.link(tmp_name, target)  # fails if target exists: no silent replacement
                except FileExistsError:
                    raise ArtifactExists(key) from None
        finally:
            if os.path.exists(tmp_name):
                os.unlink(tmp_name)
        return StoredObject(key=key, size_bytes=digest.size_bytes, sha256=digest.sha256)

    def download(self, key: str, dest: Path) -> None:
        shutil.copyfile(self._path(key), dest)

    def iter_bytes(self, key: str) -> Iterator[bytes]:
        with self._path(key).open("rb") as handle:
            while chunk := handle.read(CHUNK_BYTES):
                yield chunk

    def exists(self, key: str) -> bool:
        return self._path(key).is_file()

    def size(self, key: str) -> int:
        return self._path(key).stat().st_size

    def presigned_url(self, key: str) -> str | None:
        return None

    def delete_prefix(self, prefix: str) -> int:
        """Remove every object under ``prefix`` (a folder here); returns how many there were."""
        folder = self._path(prefix.rstrip("/"))
        if not folder.is_dir():
            return 0
        count = sum(1 for path in folder.rglob("*") if path.is_file())
        shutil.rmtree(folder)
        return count

    def check(self) -> None:
        self.root.mkdir(parents=True, exist_ok=True)
        if not os.access(self.root, os.W_OK):
            raise StoreUnavailable(f"{self.root} is not writable")


def _http_status(error) -> int:
    return int(error.response.get("ResponseMetadata", {}).get("HTTPStatusCode") or 0)


class S3Store:
    """Objects in one S3 bucket (AWS or any S3-compatible server); downloads are presigned redirects."""

    def __init__(self, settings: Settings) -> None:
        import boto3
        from botocore.config import Config

        self.bucket = settings.s3_bucket
        self.expiry_s = settings.s3_presign_expiry_s
        common = dict(
            region_name=settings.s3_region,
            aws_access_key_id=settings.s3_access_key_id,
            aws_secret_access_key=settings.s3_secret_access_key,
            config=Config(signature_version="s3v4", retries={"max_attempts": 3, "mode": "standard"},
                          s3={"addressing_style": "path"}),
        )
        self.client = boto3.client("s3", endpoint_url=settings.s3_endpoint_url, **common)
        public = settings.s3_public_endpoint_url or settings.s3_endpoint_url
        self.public_client = boto3.client("s3", endpoint_url=public, **common)

    def _call(self, fn, **kwargs):
        from botocore.exceptions import BotoCoreError, ClientError, EndpointConnectionError

        try:
            return fn(Bucket=self.bucket, **kwargs)
        except (EndpointConnectionError, ConnectionError) as exc:
            raise StoreUnavailable(str(exc)) from exc
        except ClientError as exc:
            # botocore has already retried a 5xx (standard mode); one still failing is the store's outage, which a
            # stage waits out like a refused connection: seaweedfs, restarted, answers InternalError until its
            # volume server has registered again with its master
            if _http_status(exc) >= 500:
                raise StoreUnavailable(str(exc)) from exc
            raise
        except BotoCoreError as exc:
            raise StoreUnavailable(str(exc)) from exc

    def put_file(self, key: str, path: Path, *, overwrite: bool = False) -> StoredObject:
        from botocore.exceptions import ClientError

        digest = file_digest(path)
        extra = {} if overwrite else {"IfNoneMatch": "*"}  # conditional write: refuse an existing key
        try:
            with path.open("rb") as body:
                self._call(self.client.put_object, Key=key, Body=body, ChecksumSHA256=_b64_sha(digest.sha256),
                           **extra)
        except ClientError as exc:
            if exc.response.get("Error", {}).get("Code") in {"PreconditionFailed", "ConditionalRequestConflict"}:
                raise ArtifactExists(key) from None
            raise
        return StoredObject(key=key, size_bytes=digest.size_bytes, sha256=digest.sha256)

    def download(self, key: str, dest: Path) -> None:
        response = self._call(self.client.get_object, Key=key)
        with dest.open("wb") as handle:
            for chunk in response["Body"].iter_chunks(CHUNK_BYTES):
                handle.write(chunk)

    def iter_bytes(self, key: str) -> Iterator[bytes]:
        response = self._call(self.client.get_object, Key=key)
        yield from response["Body"].iter_chunks(CHUNK_BYTES)

    def exists(self, key: str) -> bool:
        from botocore.exceptions import ClientError

        try:
            self._call(self.client.head_object, Key=key)
            return True
        except ClientError as exc:
            if exc.response.get("Error", {}).get("Code") in {"404", "NoSuchKey", "NotFound"}:
                return False
            raise

    def size(self, key: str) -> int:
        return int(self._call(self.client.head_object, Key=key)["ContentLength"])

    def presigned_url(self, key: str) -> str | None:
        return self.public_client.generate_presigned_url(
            "get_object", Params={"Bucket": self.bucket, "Key": key}, ExpiresIn=self.expiry_s
        )

    def delete_prefix(self, prefix: str) -> int:
        """Remove every object under ``prefix``, a page of up to 1000 keys at a time; returns how many."""
        removed = 0
        while True:
            listing = self._call(self.client.list_objects_v2, Prefix=prefix, MaxKeys=1000)
            keys = [{"Key": item["Key"]} for item in listing.get("Contents", [])]
            if not keys:
                return removed
            answer = self._call(self.client.delete_objects, Delete={"Objects": keys, "Quiet": True})
            if answer.get("Errors"):
                raise StoreUnavailable(f"{len(answer['Errors'])} objects under {prefix} were not removed")
            removed += len(keys)

    def check(self) -> None:
        self._call(self.client.head_bucket)

    def ensure_bucket(self, cors_origins: list[str] | None = None) -> None:
        """Create the bucket if it is missing; give it a GET/HEAD CORS rule for ``cors_origins`` if it has none."""
        from botocore.exceptions import ClientError

        try:
            self._call(self.client.head_bucket)
        except ClientError:
            self._call(self.client.create_bucket)
        if cors_origins:
            self.ensure_download_cors(cors_origins)

    def ensure_download_cors(self, origins: list[str]) -> bool:
        """Let pages from ``origins`` fetch presigned downloads; a bucket's existing rules are never replaced.

        Returns whether a rule was written.
        """
        from botocore.exceptions import ClientError

        try:
            self._call(self.client.get_bucket_cors)
            return False
        except ClientError as exc:
            if exc.response.get("Error", {}).get("Code") != "NoSuchCORSConfiguration":
                raise
        rule = {"AllowedMethods": ["GET", "HEAD"], "AllowedOrigins": origins, "AllowedHeaders": ["*"],
                "ExposeHeaders": ["ETag", "Content-Length", "Content-Type"], "MaxAgeSeconds": 3600}
        self._call(self.client.put_bucket_cors, CORSConfiguration={"CORSRules": [rule]})
        return True


def _b64_sha(hex_digest: str) -> str:
    import base64

    return base64.b64encode(bytes.fromhex(hex_digest)).decode()


def make_store(settings: Settings) -> ArtifactStore:
    """The store the settings name."""
    if settings.store == "s3":
        return S3Store(settings)
    return LocalStore(settings.resolved_store_dir())
