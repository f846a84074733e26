"""Artifact stores: the local folder and S3 on a real seaweedfs server, behind one interface."""

from __future__ import annotations

import hashlib
import threading
import uuid
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer

import httpx
import pytest

from pipeline.errors import InvalidInput
from worker.settings import Settings
from botocore.exceptions import ClientError

from worker.store import ArtifactExists, LocalStore, S3Store, StoreUnavailable, artifact_key


@pytest.fixture(params=["local", "s3"])
def store(request, tmp_path):
    if request.param == "local":
        return LocalStore(tmp_path / "artifacts")
    server = request.getfixturevalue("s3_server")
    return S3Store(Settings(store="s3", s3_bucket="garmentdreamer-test", s3_endpoint_url=server.endpoint,
                            s3_access_key_id="test", s3_secret_access_key="test"))


def test_put_records_size_and_sha_and_reads_back_the_bytes(store, tmp_path):
    payload = bytes(range(256)) * 4099  # > 1 MiB: several chunks
    source = tmp_path / "garment.glb"
    source.write_bytes(payload)
    key = artifact_key(f"job{tmp_path.name[-8:]}", "export", "garment.glb")
    stored = store.put_file(key, source)
    assert stored.size_bytes == len(payload) and stored.sha256 == hashlib.sha256(payload).hexdigest()
    assert store.exists(key) and not store.exists(key + "x")
    assert b"".join(store.iter_bytes(key)) == payload
    store.download(key, tmp_path / "back.glb")
    assert (tmp_path / "back.glb").read_bytes() == payload


def test_an_existing_key_is_never_replaced_silently(store, tmp_path):
    first, second = tmp_path / "a.json", tmp_path / "b.json"
    first.write_text('{"v": 1}')
    second.write_text('{"v": 2}')
    key = artifact_key(f"job{tmp_path.name[-8:]}", "parse", "spec.json")
    store.put_file(key, first)
    with pytest.raises(ArtifactExists):
        store.put_file(key, second)
    assert b"".join(store.iter_bytes(key)) == b'{"v": 1}'
    store.put_file(key, second, overwrite=True)
    assert b"".join(store.iter_bytes(key)) == b'{"v": 2}'


def test_s3_presigned_url_serves_the_object(s3_server, tmp_path):
    store = S3Store(Settings(store="s3", s3_bucket="garmentdreamer-test", s3_endpoint_url=s3_server.endpoint,
                             s3_access_key_id="test", s3_secret_access_key="test", s3_presign_expiry_s=60))
    source = tmp_path / "preview.png"
    source.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 100)
    key = artifact_key("presignjob", "export", "preview.png")
    store.put_file(key, source)
    url = store.presigned_url(key)
    assert "X-Amz-Signature=" in url and "X-Amz-Expires=60" in url
    assert httpx.get(url).content == source.read_bytes()
    store.check()


@pytest.mark.parametrize(("job", "stage", "file"), [
    ("..", "parse", "spec.json"), ("job", "../other", "x"), ("job", "parse", "../../etc/passwd"),
    ("job", "parse", "a/b"), ("job", "parse", ""), ("job/../x", "parse", "f"), ("job", "parse", ".hidden"),
])
def test_keys_cannot_leave_their_job(job, stage, file):
    with pytest.raises(InvalidInput):
        artifact_key(job, stage, file)


def test_local_store_refuses_a_raw_key_outside_its_root(tmp_path):
    store = LocalStore(tmp_path / "artifacts")
    with pytest.raises(InvalidInput):
        store.exists("../../outside")


def _s3_settings(server, bucket: str, **extra) -> Settings:
    return Settings(store="s3", s3_bucket=bucket, s3_endpoint_url=server.endpoint, s3_access_key_id="test",
                    s3_secret_access_key="test", **extra)


def test_prepared_bucket_lets_the_viewers_origin_fetch_downloads(s3_server, tmp_path):
    from worker.migrate import prepare_store

    settings = _s3_settings(s3_server, f"cors-{uuid.uuid4().hex[:8]}", s3_cors_origins="http://viewer.test")
    prepare_store(settings)
    store = S3Store(settings)
    rules = store.client.get_bucket_cors(Bucket=settings.s3_bucket)["CORSRules"]
    assert [(r["AllowedOrigins"], sorted(r["AllowedMethods"])) for r in rules] == [(["http://viewer.test"],
                                                                                    ["GET", "HEAD"])]
    # A browser asks before fetching a cross-origin download; only the viewer's origin is let through.
    # (No object is written: the shared test server has no volumes to spare for a second bucket.)
    url = store.presigned_url(artifact_key("corsjob", "export", "garment.glb"))
    asked = {"Access-Control-Request-Method": "GET"}
    allowed = httpx.options(url, headers={"Origin": "http://viewer.test", **asked})
    assert allowed.headers.get("access-control-allow-origin") == "http://viewer.test"
    assert "GET" in allowed.headers.get("access-control-allow-methods", "")
    other = httpx.options(url, headers={"Origin": "http://elsewhere.test", **asked})
    assert "access-control-allow-origin" not in other.headers


def test_prepare_store_keeps_a_buckets_own_cors_rules(s3_server, tmp_path):
    from worker.migrate import prepare_store

    settings = _s3_settings(s3_server, f"own-{uuid.uuid4().hex[:8]}")
    store = S3Store(settings)
    store.client.create_bucket(Bucket=settings.s3_bucket)
    own = [{"AllowedMethods": ["GET"], "AllowedOrigins": ["https://shop.example"], "MaxAgeSeconds": 60}]
    store.client.put_bucket_cors(Bucket=settings.s3_bucket, CORSConfiguration={"CORSRules": own})
    prepare_store(settings)
    rules = store.client.get_bucket_cors(Bucket=settings.s3_bucket)["CORSRules"]
    assert [r["AllowedOrigins"] for r in rules] == [["https://shop.example"]]


class _FailingS3(BaseHTTPRequestHandler):
    """An S3 endpoint in an outage: every request gets S3's 500 InternalError (what seaweedfs answers while its
    volume server has not yet re-registered after a restart)."""

    requests = 0

    def do_GET(self):
        type(self).requests += 1
        body = (b'<?xml version="1.0" encoding="UTF-8"?><Error><Code>InternalError</Code>'
                b"<Message>We encountered an internal error, please try again.</Message></Error>")
        self.send_response(500)
        self.send_header("Content-Type", "application/xml")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


def test_a_server_error_that_outlasts_the_retries_is_an_outage_and_a_missing_key_is_not(s3_server, tmp_path):
    server = ThreadingHTTPServer(("127.0.0.1", 0), _FailingS3)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    try:
        failing = S3Store(Settings(store="s3", s3_bucket="garmentdreamer-test",
                                   s3_endpoint_url=f"http://127.0.0.1:{server.server_port}",
                                   s3_access_key_id="test", s3_secret_access_key="test"))
        with pytest.raises(StoreUnavailable, match="InternalError"):
            failing.download("jobs/x/parse/spec.json", tmp_path / "spec.json")
        assert _FailingS3.requests == 4  # the request and botocore's three retries (max_attempts=3) first
    finally:
        server.shutdown()
        server.server_close()
    live = S3Store(Settings(store="s3", s3_bucket="garmentdreamer-test", s3_endpoint_url=s3_server.endpoint,
                            s3_access_key_id="test", s3_secret_access_key="test"))
    with pytest.raises(ClientError) as missing:  # a 404 is an answer, not an outage: no retry would change it
        live.download(f"jobs/{uuid.uuid4().hex}/parse/spec.json", tmp_path / "spec.json")
    assert not isinstance(missing.value, StoreUnavailable)
