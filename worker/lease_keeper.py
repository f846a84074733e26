"""``python -m worker.lease_keeper``: renews one stage attempt's lease from a process of its own.

The attempt's heartbeat thread (``worker.execute``) cannot run while the stage holds the GIL: xatlas holds it for
its whole unwrap (29 s for a 10k-vertex sphere on a loaded machine), so the lease ran out under a live stage, the
sweeper re-queued it, and the fault campaign saw a texture stage started three times and its job failed
(``attempts_exhausted``). This process shares no GIL with the stage. It renews while the process that started it is
alive and holds its end of the pipe: a SIGKILLed stage process leaves it reparented and its pipe closed, and it
stops at once, so a dead attempt's lease still runs out as before.

Input: the database URL on the environment (``GARMENTDREAMER_LEASE_DATABASE_URL``, never on the command line, where
``ps`` shows it); job id, stage, claim token and lease seconds as arguments. It exits when its stdin closes, when
its parent is gone, or when the claim is no longer held (another attempt took the stage, it ended, or its lease ran
out before a renewal came).
"""

from __future__ import annotations

import os
import select
import sys

import datetime as dt

from sqlalchemy import update
from sqlalchemy.exc import SQLAlchemyError

from worker.db import StageRun, session_scope, utcnow
from worker.jobs import Claim

URL_VARIABLE = "GARMENTDREAMER_LEASE_DATABASE_URL"


def keep(db_url: str, claim: Claim, lease_s: float, parent_pid: int) -> str:
    """Renew every lease/4 until told to stop; returns why it stopped."""
    interval_s = lease_s / 4
    while True:
        ready, _, _ = select.select([sys.stdin], [], [], interval_s)
        if ready and not sys.stdin.buffer.read1(1):
            return "released"  # the attempt closed the pipe: it ended, or its process died
        if os.getppid() != parent_pid:
            return "parent gone"
        try:
            with session_scope(db_url) as session:
                if not renew_unexpired(session, claim, lease_s):
                    return "claim lost"
        except SQLAlchemyError:
            continue  # the database is away: the next tick tries again (as the heartbeat does)


def renew_unexpired(session, claim: Claim, lease_s: float) -> bool:
    """Renew the lease only while it has not run out: an expired lease is the sweeper's to re-queue, and a keeper
    that outlived its attempt by one renewal (its last write waited on a lock) must not bring it back."""
    now = utcnow()
    result = session.execute(
        update(StageRun)
        .where(StageRun.job_id == claim.job_id, StageRun.stage == claim.stage, StageRun.claim_token == claim.token,
               StageRun.state == "running", StageRun.lease_expires_at > now)
        .values(lease_expires_at=now + dt.timedelta(seconds=lease_s))
    )
    return result.rowcount == 1


def main(argv: list[str] | None = None) -> None:
    job_id, stage, token, lease_s, parent_pid = (argv or sys.argv[1:])[:5]
    keep(os.environ[URL_VARIABLE], Claim(job_id=job_id, stage=stage, token=token, attempt=0), float(lease_s),
         int(parent_pid))


if __name__ == "__main__":
    main()
