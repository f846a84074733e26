"""Where one queued stage run stands in ``schedule.queue_order``, without reading and ranking the whole queue.

Every submit answers with its job's queue position and the estimated wait, and every status read of a waiting job
does too; ranking all queued runs in Python for that cost ~1.5 ms of a ~4 ms submit at 200 queued (BENCHMARKS.md,
Service). The order's rank key is (lane, turn, key last served, key's oldest job, within-key order), so what goes
ahead of one run follows from counts:

- every run of a lighter lane;
- in its own lane, the ``t`` runs of its own key that come before it (its turn is ``t``);
- in its own lane, from each other key: ``min(n, t)`` of its ``n`` runs, one more when that key has a run in
  turn ``t`` and was served longer ago (or waited longer).

Draft runs that do not drape never change lane, so the database counts them per key and stage; only the runs that
can age from a heavier lane, and the runs of a key whose group is only partly ahead (for the wait, which depends on
which of its stages those are), are read one by one. ``tests/service/test_queue_rank.py`` checks the position and
the wait against ``queue_order`` on random queues.
"""

from __future__ import annotations

import datetime as dt
from collections import Counter, defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field

from sqlalchemy import and_, bindparam, case, func, not_, or_, select
from sqlalchemy.orm import Session

from worker.db import ACTIVE_STATES, Job, StageRun, as_utc, utcnow
from worker import estimates
from worker.jobs import InsertedRun
from worker.schedule import EPOCH, LANES, LAST_SERVED, SERVED_WINDOW, aged_lane, base_lane

LIGHT_PRESET = next(preset for preset, lane in LANES.items() if lane == 0)
"""A job of this preset that does not drape is in lane 0 and never ages: its runs are counted, not read."""

_STARTED_KEY = case((Job.state == "running", 0), else_=1)
"""The first part of the within-key order (a started job goes first), as SQL."""

_IS_LIGHT = and_(Job.preset == LIGHT_PRESET, not_(Job.drapes))

_ON_QUEUE = and_(StageRun.queue == bindparam("queue"), StageRun.state == "queued", Job.state.in_(ACTIVE_STATES))

_BEFORE_TARGET = or_(
    _STARTED_KEY < bindparam("started_key"),
    and_(_STARTED_KEY == bindparam("started_key"),
         or_(Job.seq < bindparam("seq"), and_(Job.seq == bindparam("seq"), StageRun.position < bindparam("position")))),
)
"""A run that comes before the target run within their key (the key's order: started first, submit order, stage)."""

_QUEUED_GROUPS = (
    # One scan of the queue: a key's light runs of one stage collapse into one row; a run that can age is a row of
    # its own (grouped by its id), with its queued_at, job seq, state and position as the aggregates of one row.
    select(Job.owner, StageRun.stage, Job.preset, Job.drapes, func.count(), func.min(Job.seq),
           func.sum(case((_BEFORE_TARGET, 1), else_=0)), func.max(StageRun.queued_at), func.min(_STARTED_KEY),
           func.max(StageRun.position))
    .select_from(StageRun).join(Job, Job.id == StageRun.job_id)
    .where(_ON_QUEUE)
    .group_by(Job.owner, StageRun.stage, Job.preset, Job.drapes, case((_IS_LIGHT, None), else_=StageRun.id))
)
_RUNNING_RUNS = (
    select(StageRun.stage, StageRun.started_at, Job.stage, Job.stage_progress, Job.params)
    .join(Job, Job.id == StageRun.job_id)
    .where(StageRun.queue == bindparam("queue"), StageRun.state == "running", Job.state.in_(ACTIVE_STATES))
)
_LIGHT_RUNS_OF = (
    select(StageRun.stage, StageRun.position, Job.seq, Job.owner, Job.state)
    .select_from(StageRun).join(Job, Job.id == StageRun.job_id)
    .where(_ON_QUEUE, _IS_LIGHT, Job.owner.in_(bindparam("owners", expanding=True)))
)


@dataclass
class _Group:
    """The queued runs of one key in one lane, as far as the rank needs them."""

    count: int = 0
    oldest_seq: int | None = None
    stages: Counter = field(default_factory=Counter)
    """(stage, preset) -> runs."""
    before_target: int = 0
    """Runs that come before the target run within the key (used for the target's own key)."""
    stages_before: Counter = field(default_factory=Counter)
    """(stage, preset) -> those runs."""
    heavy: list = field(default_factory=list)
    """(within-key order, stage, preset) of the runs read one by one."""

    def add(self, count: int, oldest_seq: int, stage: str, preset: str, before: int) -> None:
        self.count += count
        self.oldest_seq = oldest_seq if self.oldest_seq is None else min(self.oldest_seq, oldest_seq)
        self.stages[(stage, preset)] += count
        self.before_target += before
        if before:
            self.stages_before[(stage, preset)] += before


@dataclass(frozen=True)
class Rank:
    """The runs that start before one queued run."""

    ahead: int
    stages_ahead: Counter
    """(stage, preset) -> how many of the runs ahead are that stage of a job of that preset."""


def rank_of(session: Session, job: Job, run: StageRun | InsertedRun, *, lane_aging_s: float, now: dt.datetime) -> Rank:
    """How many queued runs of ``run.queue`` ``queue_order`` puts before ``run`` (a queued run of ``job``)."""
    connection = session.connection()
    now_naive = now.astimezone(dt.timezone.utc).replace(tzinfo=None)
    target_within = (0 if job.state == "running" else 1, job.seq, run.position)
    target_lane = aged_lane(base_lane(job.preset, bool(job.drapes)), run.queued_at, now_naive, lane_aging_s)
    params = {"queue": run.queue, "started_key": target_within[0], "seq": job.seq, "position": run.position}

    groups: dict[tuple[int, str], _Group] = defaultdict(_Group)
    rows = connection.execute(_QUEUED_GROUPS, params)
    for owner, stage, preset, drapes, count, oldest_seq, before, queued_at, started_key, position in rows:
        lane = base_lane(preset, bool(drapes))
        if lane == 0:  # a light group: never ages
            groups[(0, owner)].add(count, oldest_seq, stage, preset, int(before or 0))
            continue
        if isinstance(queued_at, str):  # SQLite's max() of a datetime column: its text, not a datetime
            queued_at = dt.datetime.fromisoformat(queued_at)
        lane = aged_lane(lane, queued_at, now_naive, lane_aging_s)
        group = groups[(lane, owner)]
        group.add(1, oldest_seq, stage, preset, int(before or 0))
        group.heavy.append(((started_key, oldest_seq, position), stage, preset))

    ahead, stages_ahead = 0, Counter()
    for (lane, _owner), group in groups.items():
        if lane < target_lane:
            ahead += group.count
            stages_ahead.update(group.stages)

    own = groups.get((target_lane, job.owner), _Group())
    turn = own.before_target
    ahead += turn
    stages_ahead.update(own.stages_before)

    rivals = {owner: group for (lane, owner), group in groups.items() if lane == target_lane and owner != job.owner}
    if not rivals:
        return Rank(ahead, stages_ahead)
    served = dict(connection.execute(LAST_SERVED, {"owners": sorted([job.owner, *rivals]), "queue": run.queue,
                                                     "since": now - SERVED_WINDOW}).all())
    own_turn_key = (as_utc(served.get(job.owner)) or EPOCH, own.oldest_seq if own.count else job.seq)
    taken: dict[str, int] = {}
    for owner, group in rivals.items():
        taken[owner] = min(group.count, turn)
        if group.count > turn and (as_utc(served.get(owner)) or EPOCH, group.oldest_seq) < own_turn_key:
            taken[owner] += 1
        ahead += taken[owner]
    partly = sorted(owner for owner, n in taken.items() if 0 < n < rivals[owner].count)
    light_runs = _light_runs_by_owner(connection, run.queue, partly) if partly and target_lane == 0 else {}
    for owner, n in taken.items():
        stages_ahead.update(_first_runs(rivals[owner], n, light_runs.get(owner, [])))
    return Rank(ahead, stages_ahead)


def _light_runs_by_owner(connection, queue: str, owners: list[str]) -> dict[str, list]:
    """The light queued runs of these keys, one read for all of them: (within-key order, stage, preset) each."""
    out: dict[str, list] = defaultdict(list)
    for stage, position, seq, owner, state in connection.execute(_LIGHT_RUNS_OF, {"queue": queue, "owners": owners}):
        out[owner].append(((0 if state == "running" else 1, seq, position), stage, LIGHT_PRESET))
    return out


def _first_runs(group: _Group, taken: int, light_runs: list) -> Counter:
    """(stage, preset) counts of the first ``taken`` runs of one key's group in its within-key order
    (``light_runs``: the key's light runs, read only when its group is partly ahead in the lightest lane)."""
    if taken >= group.count:
        return group.stages
    if taken == 0:
        return Counter()
    runs = sorted([*group.heavy, *light_runs], key=lambda item: item[0])
    return Counter((stage, preset) for _within, stage, preset in runs[:taken])


@dataclass(frozen=True)
class Waiting:
    """A job whose next stage is queued: how many tasks go before it on its queue, and for about how long."""

    stage: str
    queue: str
    position: int
    """1 = the next to start on its queue."""
    ahead: int
    """Tasks that start or finish before it: the stages running on its queue plus the queued ones ordered first."""
    eta_s: float
    """Estimated seconds until it starts, from the recorded stage times of those tasks' presets."""


def waiting_of(session: Session, job: Job, *, lane_aging_s: float,
               runs: Sequence[StageRun | InsertedRun] | None = None) -> Waiting | None:
    """Where the job's queued stage stands, or None when the job has no queued stage (running, ended).

    ``runs``: the job's stage runs when the caller has them already (no query then).
    """
    if job.state not in ACTIVE_STATES:
        return None
    if runs is None:
        runs = list(session.scalars(select(StageRun).where(StageRun.job_id == job.id)))
    run = min((r for r in runs if r.state == "queued"), key=lambda r: r.position, default=None)
    if run is None:
        return None
    now = utcnow()
    rank = rank_of(session, job, run, lane_aging_s=lane_aging_s, now=now)
    running = session.connection().execute(_RUNNING_RUNS, {"queue": run.queue}).all()
    recorded = estimates.recorded_stage_s(session)

    left_running = 0.0
    for stage, started_at, job_stage, stage_progress, params in running:
        full = estimates.stage_estimate_s(recorded, stage, str((params or {}).get("preset")))
        done = stage_progress if job_stage == stage else 0.0
        elapsed = (now - as_utc(started_at)).total_seconds() if started_at else 0.0
        # a stage's own progress says how far it is; before its first report, the time it has run does
        left_running += full * (1.0 - done) if done > 0 else max(full - elapsed, 0.0)
    queued_ahead = sum(count * estimates.stage_estimate_s(recorded, stage, preset)
                       for (stage, preset), count in rank.stages_ahead.items())
    slots = max(1, len(running))  # the slots known busy on this queue; an idle one would have taken it already
    return Waiting(stage=run.stage, queue=run.queue, position=rank.ahead + 1, ahead=rank.ahead + len(running),
                   eta_s=round((left_running + queued_ahead) / slots, 1))
