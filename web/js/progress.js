// The job view's state, rebuilt from the job record and then folded forward one SSE event at a time. Pure
// functions over plain objects, so a reload (which replays the stream from its start) lands on the same state.

// deleted / expired: the record is kept, the job's files were removed (DELETE /v1/jobs/{id}, or its age).
export const GONE_STATES = new Set(["deleted", "expired"]);
export const TERMINAL_STATES = new Set(["succeeded", "failed", "canceled", ...GONE_STATES]);
// A job only moves forward: queued -> running -> an end (-> gone). The stream replays from its start after a
// reload, so an old "queued" must not undo a "succeeded" read from the job record.
const STATE_RANK = { queued: 0, running: 1, succeeded: 2, failed: 2, canceled: 2, deleted: 3, expired: 3 };

/** A wall-clock instant in ms from the API's ISO strings or epoch seconds; null when absent or unreadable. */
export function parseTimeMs(value) {
  if (value === null || value === undefined || value === "") return null;
  if (typeof value === "number") return value > 1e12 ? value : value * 1000;
  // A naive ISO string from the server is UTC; Date would read it as local time.
  const text = /[zZ]|[+-]\d\d:?\d\d$/.test(value) ? value : `${value}Z`;
  const ms = Date.parse(text);
  return Number.isNaN(ms) ? null : ms;
}

function stageEntry(name) {
  return { name, status: "pending", progress: 0, startedMs: null, seconds: null, message: "" };
}

// The API's stage-run states, as the view names them.
const RUN_STATUS = { succeeded: "done", running: "running", failed: "failed", canceled: "canceled" };

function stageNames(list) {
  if (!Array.isArray(list)) return [];
  return list.map((s) => (typeof s === "string" ? s : s?.name)).filter(Boolean);
}

function stageFromRecord(record) {
  const stage = stageEntry(typeof record === "string" ? record : record.name);
  if (typeof record === "object") {
    stage.status = RUN_STATUS[record.state] ?? "pending";
    stage.seconds = record.seconds ?? null;
    if (stage.status === "done") stage.progress = 1;
  }
  return stage;
}

/**
 * The model for a job record from GET /v1/jobs/{id}.
 * @returns {{id, prompt, state, queuePosition, stages: object[], current: string|null, overall: number,
 *            startedMs: number|null, finishedMs: number|null, error: object|null, previews: object[]}}
 */
export function modelFromJob(job) {
  const records = (Array.isArray(job.stages) && job.stages.length ? job.stages : job.plan) ?? [];
  const model = {
    id: job.id,
    prompt: job.prompt ?? job.params?.prompt ?? "",
    state: job.state ?? "queued",
    queuePosition: job.queue_position ?? null,
    stages: records.filter((r) => r && (typeof r === "string" || r.name)).map(stageFromRecord),
    current: job.stage ?? null,
    overall: clamp01(job.progress ?? 0),
    startedMs: parseTimeMs(job.started_at ?? job.created_at),
    finishedMs: parseTimeMs(job.finished_at ?? job.ended_at),
    error: job.error ?? null,
    previews: [],
    waiting: null,
  };
  if (job.waiting && !TERMINAL_STATES.has(model.state)) setWaiting(model, job.waiting);
  if (TERMINAL_STATES.has(model.state) && model.finishedMs === null) model.finishedMs = parseTimeMs(job.updated_at);
  const running = model.stages.find((s) => s.name === model.current && s.status === "running");
  if (running) running.progress = clamp01(job.stage_progress ?? 0);
  return model;
}

// The job's next stage is queued behind other work: {stage, position, ahead, eta_s} from the job record's "waiting"
// or a "waiting" event; cleared when a stage starts or the job ends.
function setWaiting(model, data) {
  if (!data || !data.stage) return;
  model.waiting = { stage: data.stage, position: data.position ?? null, ahead: data.ahead ?? 0, etaS: data.eta_s ?? null };
  if (data.position !== undefined) model.queuePosition = data.position;
  const stage = ensureStage(model, data.stage);
  if (stage.status === "pending") stage.status = "waiting";
}

/** "template: waiting (2 ahead, ~40 s)", as the SDK and the command line write it; "" when nothing waits. */
export function waitingText(waiting) {
  if (!waiting) return "";
  const eta = waiting.etaS === null || waiting.etaS === undefined ? "" : `, ~${formatSeconds(waiting.etaS)}`;
  return `${waiting.stage}: waiting (${waiting.ahead} ahead${eta})`;
}

function clamp01(x) {
  const v = Number(x);
  return Number.isFinite(v) ? Math.min(Math.max(v, 0), 1) : 0;
}

function ensureStage(model, name) {
  let stage = model.stages.find((s) => s.name === name);
  if (!stage) {
    stage = stageEntry(name);
    model.stages.push(stage);
  }
  return stage;
}

function eventTimeMs(data, nowMs) {
  return parseTimeMs(data.time ?? data.ts ?? data.at ?? data.created_at) ?? nowMs;
}

// Without an overall figure from the server: finished stages count whole, the running one by its fraction.
function overallFromStages(model) {
  if (!model.stages.length) return model.overall;
  const worth = (s) => (s.status === "done" ? 1 : s.status === "running" ? s.progress : 0);
  const sum = model.stages.reduce((acc, s) => acc + worth(s), 0);
  return clamp01(sum / model.stages.length);
}

/**
 * Fold one event into the model (in place) and return it.
 * @param {object} model from modelFromJob
 * @param {string} type the SSE "event:" name (or the payload's own "type")
 * @param {object} data the parsed JSON payload
 * @param {number} nowMs the clock, for events that carry no time of their own
 */
export function applyEvent(model, type, data, nowMs = Date.now()) {
  const kind = type && type !== "message" ? type : data.type ?? data.event ?? "";
  const at = eventTimeMs(data, nowMs);
  if (Array.isArray(data.stages)) {
    for (const name of stageNames(data.stages)) ensureStage(model, name);
  }
  if (data.queue_position !== undefined) model.queuePosition = data.queue_position;

  // An ended job's stages are settled (the record said how); replayed events may still bring its previews.
  const settled = TERMINAL_STATES.has(model.state);
  switch (kind) {
    case "state":
    case "state_changed":
    case "job":
      // an ended job may still go (deleted or expired): that one state moves past an end
      const moves = !settled || (GONE_STATES.has(data.state) && !GONE_STATES.has(model.state));
      if (data.state && moves && (STATE_RANK[data.state] ?? 0) >= (STATE_RANK[model.state] ?? 0)) {
        model.state = data.state;
      }
      if (model.state === "running" && model.startedMs === null) model.startedMs = at;
      if (TERMINAL_STATES.has(model.state)) {
        model.finishedMs = model.finishedMs ?? at;
        model.waiting = null;
        if (model.state === "succeeded") {
          for (const s of model.stages) if (s.status !== "done") { s.status = "done"; s.progress = 1; }
          model.overall = 1;
        }
      }
      if (data.error && !settled) model.error = data.error;
      if (model.state === "failed" && !settled) markFailed(model, data.error?.stage ?? data.stage ?? model.current);
      break;
    case "waiting":
      if (!settled) setWaiting(model, data);
      break;
    case "stage_started": {
      if (settled) break;
      // Only the waiting stage's own start ends the wait: a replayed start of an earlier stage does not.
      if (model.waiting && model.waiting.stage === data.stage) model.waiting = null;
      const stage = ensureStage(model, data.stage);
      // A replayed start of a stage the record already counts as done (or running) must not set it back; a
      // re-run after its worker died (attempt 2+) does start over.
      const rerun = (data.attempt ?? 1) > 1;
      if (stage.status === "done" && !rerun) break;
      if (stage.status !== "running" || rerun) stage.progress = 0;
      stage.status = "running";
      stage.startedMs = at;
      model.current = data.stage;
      if (model.state === "queued") model.state = "running";
      if (model.startedMs === null) model.startedMs = at;
      model.queuePosition = null;
      break;
    }
    case "progress": {
      if (data.stage && !settled) {
        const stage = ensureStage(model, data.stage);
        if (stage.status === "pending") stage.status = "running";
        stage.progress = Math.max(stage.progress, clamp01(stageFraction(data)));
        if (data.message) stage.message = data.message;
        model.current = data.stage;
      }
      break;
    }
    case "stage_finished": {
      if (settled) break;
      const stage = ensureStage(model, data.stage);
      stage.status = "done";
      stage.progress = 1;
      stage.seconds = data.seconds ?? (stage.startedMs !== null ? (at - stage.startedMs) / 1000 : null);
      break;
    }
    case "preview": {
      const artifact = data.artifact ?? data.name;
      if (artifact && !model.previews.some((p) => p.artifact === artifact)) {
        model.previews.push({ artifact, stage: data.stage ?? "", file: data.file ?? artifact.split("/").pop() });
      }
      break;
    }
    case "error":
    case "failed":
      if (settled) break;
      model.state = "failed";
      model.error = data.error ?? data;
      model.finishedMs = model.finishedMs ?? at;
      markFailed(model, model.error.stage ?? data.stage ?? model.current);
      break;
    default:
      break;
  }

  const overall = overallOf(kind, data);
  // Overall never moves backwards: a server figure wins when given, else the stage count estimates it.
  if (overall !== undefined && overall !== null) model.overall = Math.max(model.overall, clamp01(overall));
  else model.overall = Math.max(model.overall, overallFromStages(model));
  return model;
}

// The service sends "stage_progress" (within the stage) and "progress" (overall) on every event; a bare pipeline
// progress event (pipeline/stage.py) has only "progress", and it is the stage's own fraction.
function stageFraction(data) {
  return "stage_progress" in data ? data.stage_progress : data.progress ?? 0;
}

function overallOf(kind, data) {
  if (data.overall !== undefined) return data.overall;
  if (kind === "progress" && !("stage_progress" in data)) return undefined;
  return data.progress;
}

function markFailed(model, stageName) {
  if (!stageName) return;
  ensureStage(model, stageName).status = "failed";
}

/** Seconds since the job started running (frozen once it ended), or 0 before it starts. */
export function elapsedSeconds(model, nowMs = Date.now()) {
  if (model.startedMs === null) return 0;
  const end = model.finishedMs ?? nowMs;
  return Math.max(0, (end - model.startedMs) / 1000);
}

/**
 * Seconds left, extrapolating the overall rate so far; null while too little is known to say
 * (not running, or under 2% done, where the estimate swings wildly).
 */
export function secondsLeft(model, nowMs = Date.now()) {
  if (model.state !== "running") return null;
  const done = model.overall;
  const elapsed = elapsedSeconds(model, nowMs);
  if (done < 0.02 || elapsed <= 0) return null;
  return (elapsed * (1 - done)) / done;
}

/** "42 s", "3 min 05 s", "1 h 02 min". */
export function formatSeconds(seconds) {
  const s = Math.max(0, Math.round(seconds));
  if (s < 60) return `${s} s`;
  if (s < 3600) return `${Math.floor(s / 60)} min ${String(s % 60).padStart(2, "0")} s`;
  return `${Math.floor(s / 3600)} h ${String(Math.floor((s % 3600) / 60)).padStart(2, "0")} min`;
}
