"""A stage that holds the GIL keeps its lease (worker/lease_keeper.py): found by the fault campaign, where xatlas's
unwrap starved the heartbeat thread, the lease ran out under a live texture stage and its job failed."""

from __future__ import annotations

import re
import threading
import time

from pipeline.stage import JobParams
from tests.service.servers import wait_for
from worker import jobs
from worker.db import StageRun, as_utc, session_scope, utcnow
from worker.execute import _start_lease_keeper, _stop_lease_keeper

LEASE_S = 0.4


def _claimed(settings, lease_s: float = 30.0) -> jobs.Claim:
    with session_scope(settings.resolved_database_url()) as session:
        job_id = jobs.create_job(session, owner="anonymous", idempotency_key=None,
                                 params=JobParams(prompt="a red t-shirt", options={"until": "template"})).id
    with session_scope(settings.resolved_database_url()) as session:
        return jobs.claim_stage(session, job_id, "parse", worker="w@test", lease_s=lease_s)


def _lease_left_s(settings, claim) -> float:
    with session_scope(settings.resolved_database_url()) as session:
        run = session.query(StageRun).filter_by(job_id=claim.job_id, stage=claim.stage).one()
        return (as_utc(run.lease_expires_at) - utcnow()).total_seconds()


def _hold_the_gil(at_least_s: float) -> float:
    """Backtracking in ``re`` runs in C without releasing the GIL; doubled until it lasts ``at_least_s``."""
    n = 20
    while True:
        started = time.monotonic()
        re.fullmatch(r"(x+x+)+y", "x" * n)
        held = time.monotonic() - started
        if held >= at_least_s:
            return held
        n += 1


def test_the_lease_is_renewed_while_the_stage_holds_the_gil_and_no_longer_once_it_ends(embedded_settings):
    claim = _claimed(embedded_settings)
    keeper = _start_lease_keeper(embedded_settings.resolved_database_url(), claim, LEASE_S)
    ticks: list[float] = []
    stop = threading.Event()

    def tick() -> None:  # what the heartbeat thread gets to do meanwhile
        while not stop.wait(0.02):
            ticks.append(time.monotonic())

    ticker = threading.Thread(target=tick)
    ticker.start()
    try:
        # the claim's lease is long enough for the keeper to start (its imports); its renewals make it LEASE_S
        wait_for(lambda: _lease_left_s(embedded_settings, claim) < 2 * LEASE_S, 60, 0.05, "the keeper renewing")
        held_s = _hold_the_gil(6 * LEASE_S)
        assert _lease_left_s(embedded_settings, claim) > 0  # renewed throughout: the lease never ran out
    finally:
        stop.set()
        ticker.join()
    gaps = [b - a for a, b in zip(ticks, ticks[1:])]
    assert max(gaps) >= 0.9 * held_s  # the GIL really was held: no thread of this process ran meanwhile

    _stop_lease_keeper(keeper)
    assert keeper.returncode == 0
    time.sleep(2 * LEASE_S)
    assert _lease_left_s(embedded_settings, claim) < 0  # an ended attempt's lease runs out as before


def test_the_keeper_never_renews_a_lease_that_ran_out(embedded_settings):
    """A dead attempt's keeper whose last renewal waited on a lock must not bring its lease back."""
    claim = _claimed(embedded_settings, lease_s=0.001)
    time.sleep(0.05)
    keeper = _start_lease_keeper(embedded_settings.resolved_database_url(), claim, LEASE_S)
    keeper.wait(timeout=30)
    assert keeper.returncode == 0 and _lease_left_s(embedded_settings, claim) < 0
    _stop_lease_keeper(keeper)


def test_the_keeper_stops_once_another_attempt_holds_the_stage(embedded_settings):
    claim = _claimed(embedded_settings)
    keeper = _start_lease_keeper(embedded_settings.resolved_database_url(), claim, LEASE_S)
    with session_scope(embedded_settings.resolved_database_url()) as session:  # the stage is released, re-claimed
        jobs.release_claim(session, claim)
    keeper.wait(timeout=20)
    assert keeper.returncode == 0
    _stop_lease_keeper(keeper)
