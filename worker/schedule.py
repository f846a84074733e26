"""Which queued stage a free worker slot runs next, and where a waiting stage stands in that order.

A stage message on the broker is a ticket for one slot on its queue (``cpu`` / ``gpu``), not an order to run one
particular stage: when a worker takes a message it runs the queued stage run that ``queue_order`` puts first
(``worker.tasks``). Every transition to ``queued`` sends one message (and the sweeper re-sends a lost one,
``worker.sweep``), so there are never fewer tickets than queued runs; a ticket whose run was already taken by an
earlier ticket takes the next one, or does nothing. The
order lives in the job records, so it is the same on the filesystem broker and on Redis, with any number of
workers, and needs no broker priorities.

The order, most significant first:

1. lane: the job's weight (draft 0, standard 1, high 2; a drape job 2), one lane lighter per ``lane_aging_s``
   its stage has waited. Light jobs are not held behind a heavy job's long stages beyond the one already running,
   and a heavy stage still gets its turn once it has waited long enough;
2. round robin among keys: each key's first queued stage, then each key's second, ...; in each round the key whose
   latest stage started longest ago (or never) goes first, so one key's many jobs do not starve another's;
3. a job that has already started goes ahead of later jobs' first stages, so one key's jobs finish in the order
   they started instead of all together;
4. submit order, then stage order.
"""

from __future__ import annotations

import datetime as dt
from collections import defaultdict
from typing import NamedTuple

from sqlalchemy import bindparam, func, select
from sqlalchemy.orm import Session

from worker.db import ACTIVE_STATES, Job, StageRun, as_utc, utcnow

LANES = {"draft": 0, "standard": 1, "high": 2}
HEAVY_LANE = 2
EPOCH = dt.datetime(1970, 1, 1, tzinfo=dt.timezone.utc)


def lane_of(preset: str, plan_names: list[str] | None) -> int:
    """The job's weight: its preset's lane, the heaviest for a drape job (frames of cloth simulation)."""
    return base_lane(preset, "drape" in (plan_names or []))


def base_lane(preset: str, drapes: bool) -> int:
    return HEAVY_LANE if drapes else LANES.get(preset, HEAVY_LANE)


def aged_lane(lane: int, queued_at: dt.datetime | None, now_naive: dt.datetime, lane_aging_s: float) -> int:
    """``lane`` one lighter per ``lane_aging_s`` its run has waited. ``now_naive``: naive UTC (this runs once per
    queued run on every submit: naive arithmetic, not a zone attached to each row)."""
    if not lane or queued_at is None:
        return lane
    queued_naive = queued_at if queued_at.tzinfo is None else queued_at.astimezone(dt.timezone.utc).replace(tzinfo=None)
    waited_s = (now_naive - queued_naive).total_seconds()
    if waited_s < lane_aging_s:
        return lane
    return max(0, lane - int(waited_s // lane_aging_s))


def is_heavy(preset: str, plan_names: list[str]) -> bool:
    """A job the per-key cap on heavy work counts: ``high``, or any job that drapes."""
    return drapes_or_high(preset, "drape" in plan_names)


def drapes_or_high(preset: str, drapes: bool) -> bool:
    """``is_heavy`` from a job's recorded columns (``Job.preset``, ``Job.drapes``)."""
    return base_lane(preset, drapes) >= HEAVY_LANE


class Queued(NamedTuple):
    """One queued stage run, with what the order needs of its job (read as plain columns: this runs on every
    status read of a waiting job and every submit, once per queued run: a tuple is made several times faster than
    a frozen dataclass)."""

    run_id: int
    job_id: str
    stage: str
    position: int
    queued_at: dt.datetime | None
    """As the database gives it: naive UTC on SQLite, with its zone on PostgreSQL."""
    seq: int
    owner: str
    started: bool
    """The job has started (a stage of it ran)."""
    preset: str
    lane: int


SERVED_WINDOW = dt.timedelta(days=1)
"""Round robin looks at stage starts this recent; a key not served for longer counts as never served."""


# The queue's statements are built once: building a select (its clauses, their coercions) cost more than running
# it on a short queue, and the order is read on every submit and every status read of a waiting job (BENCHMARKS.md,
# Service). They run on the session's Core connection: the rows are plain tuples, no ORM entities are made.
_QUEUED_RUNS = (
    # The preset and whether the plan drapes are plain columns of the job: out of its JSON, in SQL or in Python,
    # they were half of this select with 200 jobs queued.
    select(StageRun.id, StageRun.job_id, StageRun.stage, StageRun.position, StageRun.queued_at, Job.seq,
           Job.owner, Job.state, Job.preset, Job.drapes)
    .join(Job, Job.id == StageRun.job_id)
    .where(StageRun.queue == bindparam("queue"), StageRun.state == "queued", Job.state.in_(ACTIVE_STATES))
)
LAST_SERVED = (  # owner -> its latest stage start on a queue since a time; the rank reads it too
    select(Job.owner, func.max(StageRun.started_at)).join(StageRun, StageRun.job_id == Job.id)
    .where(Job.owner.in_(bindparam("owners", expanding=True)), StageRun.queue == bindparam("queue"),
           StageRun.started_at > bindparam("since", type_=StageRun.started_at.type))
    .group_by(Job.owner)
)


def queue_order(session: Session, queue: str, *, lane_aging_s: float,
                now: dt.datetime | None = None) -> list[Queued]:
    """The queued stage runs of ``queue``, first to run first."""
    now = now or utcnow()
    connection = session.connection()
    rows = connection.execute(_QUEUED_RUNS, {"queue": queue}).all()
    if not rows:
        return []
    now_naive = now.astimezone(dt.timezone.utc).replace(tzinfo=None)
    queued = []
    for run_id, job_id, stage, position, queued_at, seq, owner, state, preset, drapes in rows:
        lane = aged_lane(base_lane(preset, bool(drapes)), queued_at, now_naive, lane_aging_s)
        queued.append(Queued(run_id, job_id, stage, position, queued_at, seq, owner, state == "running",
                             preset, lane))
    served = dict(connection.execute(LAST_SERVED, {"owners": sorted({q.owner for q in queued}), "queue": queue,
                                                     "since": now - SERVED_WINDOW}).all())

    def within_key(q: Queued) -> tuple:
        return 0 if q.started else 1, q.seq, q.position

    # Round robin: a key's first stage in a lane goes in round 0, its second in round 1, ...; each round takes the
    # keys served longest ago first. So the whole list is the expected order, not only its head.
    by_key: dict[tuple[int, str], list[Queued]] = defaultdict(list)
    for q in queued:
        by_key[(q.lane, q.owner)].append(q)
    ranked = []
    for (lane, owner), group in by_key.items():
        last_served = as_utc(served.get(owner)) or EPOCH
        group.sort(key=within_key)
        oldest = min(q.seq for q in group)  # between keys never served: the one waiting longest
        for turn, q in enumerate(group):
            ranked.append(((lane, turn, last_served, oldest, within_key(q)), q))
    return [q for _, q in sorted(ranked, key=lambda item: item[0])]


def next_run(session: Session, queue: str, *, lane_aging_s: float,
             skip: set[tuple[str, str]] = frozenset()) -> tuple[str, str] | None:
    """(job id, stage) a free slot on ``queue`` should claim now; None when nothing is queued there."""
    for q in queue_order(session, queue, lane_aging_s=lane_aging_s):
        if (q.job_id, q.stage) not in skip:
            return q.job_id, q.stage
    return None
