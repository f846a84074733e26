"""Issue 17.5: a forked worker child (Celery's prefork pool) opens its own database connections instead of
using the parent's pooled ones, whose sockets the parent keeps using. Real PostgreSQL, real os.fork."""

from __future__ import annotations

import os

from sqlalchemy import text

from worker.db import session_scope


def _backend_pid(url: str) -> int:
    with session_scope(url) as session:
        return int(session.execute(text("SELECT pg_backend_pid()")).scalar())


def test_a_forked_child_does_not_reuse_the_parents_pooled_connection(pg_url):
    pg_url = f"{pg_url}?application_name=fork-test"  # an engine of this test alone: its pool holds one connection
    parent = _backend_pid(pg_url)  # the connection goes back to the parent's pool, open
    assert _backend_pid(pg_url) == parent  # the pool hands the same one out again
    read_end, write_end = os.pipe()
    child = os.fork()
    if child == 0:  # the child: report which server process its session talked to, then leave at once
        try:
            os.close(read_end)
            os.write(write_end, str(_backend_pid(pg_url)).encode())
        finally:
            os._exit(0)
    os.close(write_end)
    reported = b""
    while chunk := os.read(read_end, 64):
        reported += chunk
    os.close(read_end)
    _, status = os.waitpid(child, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    assert reported and int(reported) != parent  # its own connection
    assert _backend_pid(pg_url) == parent  # and the parent's is still open and usable
