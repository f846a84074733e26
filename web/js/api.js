// The REST calls the page makes to /v1. Every request carries the Bearer key when one is set, which is why
// downloads and previews go through fetch (an <img src> or <a href> cannot send a header).

const KEY_STORAGE = "garmentdreamer.apiKey";

/** The API key saved in this browser, or "" (the embedded server runs without keys). */
export function apiKey() {
  return localStorage.getItem(KEY_STORAGE) || "";
}

export function setApiKey(key) {
  if (key) localStorage.setItem(KEY_STORAGE, key);
  else localStorage.removeItem(KEY_STORAGE);
}

export function authHeaders(extra = {}) {
  const key = apiKey();
  return key ? { ...extra, Authorization: `Bearer ${key}` } : { ...extra };
}

/** An error from the API, with the HTTP status and the field a 422 names (if any). */
export class ApiError extends Error {
  constructor(status, message, field = null) {
    super(message);
    this.status = status;
    this.field = field;
  }
}

// FastAPI answers 422 with {detail: [{loc: [..., field], msg}]}; our own errors with {detail: "..."} or
// {error: {code, message, field}}. One readable line either way.
function errorFromBody(status, body) {
  const own = body?.error;
  if (own && typeof own === "object" && own.message) {
    return new ApiError(status, own.message, own.field ?? null);
  }
  const detail = body && (body.detail ?? body.error);
  if (Array.isArray(detail) && detail.length) {
    const first = detail[0];
    const loc = Array.isArray(first.loc) ? first.loc.filter((p) => p !== "body") : [];
    const field = loc.length ? String(loc[loc.length - 1]) : null;
    return new ApiError(status, field ? `${field}: ${first.msg}` : String(first.msg), field);
  }
  if (detail && typeof detail === "object") {
    return new ApiError(status, detail.message || JSON.stringify(detail), detail.field || null);
  }
  if (typeof detail === "string") return new ApiError(status, detail);
  return new ApiError(status, `HTTP ${status}`);
}

async function request(method, path, body) {
  const init = { method, headers: authHeaders({ Accept: "application/json" }) };
  if (body instanceof FormData) {
    init.body = body; // the browser writes the multipart Content-Type with its boundary
  } else if (body !== undefined) {
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(body);
  }
  const response = await fetch(path, init);
  const text = await response.text();
  let parsed = null;
  try {
    parsed = text ? JSON.parse(text) : null;
  } catch {
    parsed = null;
  }
  if (!response.ok) throw errorFromBody(response.status, parsed ?? { detail: text || null });
  return parsed;
}

/** POST /v1/jobs: {prompt, seed?, preset?, options?} -> the job record (202); options as api/schemas.py JobOptions. */
export function createJob({ prompt, seed, preset, options = {} }) {
  const body = { prompt };
  if (seed !== null && seed !== undefined) body.seed = seed;
  if (preset) body.preset = preset;
  if (Object.keys(options).length) body.options = options;
  return request("POST", "/v1/jobs", body);
}

/** POST /v1/jobs/capture: the same job as createJob, with the user's capture file (multipart: job JSON + capture). */
export function createCaptureJob({ prompt, seed, preset, options = {}, file }) {
  const job = { prompt, options };
  if (seed !== null && seed !== undefined) job.seed = seed;
  if (preset) job.preset = preset;
  const form = new FormData();
  form.append("job", JSON.stringify(job));
  form.append("capture", file, file.name);
  return request("POST", "/v1/jobs/capture", form);
}

/** GET /v1/choices: {presets, default_preset, until_stages, guidance, normals, motions}, what a job may ask for. */
export function getChoices() {
  return request("GET", "/v1/choices");
}

/** GET /v1/jobs: the caller's jobs, newest first, as a plain array whatever page shape the API uses. */
export async function listJobs(limit = 20) {
  const page = await request("GET", `/v1/jobs?limit=${limit}`);
  if (Array.isArray(page)) return page;
  return page?.items ?? page?.jobs ?? page?.data ?? [];
}

export function getJob(jobId) {
  return request("GET", `/v1/jobs/${encodeURIComponent(jobId)}`);
}

export function cancelJob(jobId) {
  return request("POST", `/v1/jobs/${encodeURIComponent(jobId)}/cancel`);
}

/** GET /v1/jobs/{id}/artifacts, normalised to [{name, key, size}] where name is the bare file name. */
export async function listArtifacts(jobId) {
  const page = await request("GET", `/v1/jobs/${encodeURIComponent(jobId)}/artifacts`);
  const items = Array.isArray(page) ? page : page?.items ?? page?.artifacts ?? [];
  return items.map(normaliseArtifact);
}

// The API names artifacts "<stage>/<file>"; the page finds them by file and fetches them by full name.
function normaliseArtifact(item) {
  if (typeof item === "string") return { name: baseName(item), key: item, size: null, preview: false };
  const key = item.name ?? item.key ?? "";
  return {
    name: item.file ?? baseName(key),
    key,
    size: item.size_bytes ?? item.size ?? null,
    preview: Boolean(item.preview),
  };
}

export function baseName(path) {
  const parts = String(path).split("/");
  return parts[parts.length - 1];
}

/** URL path of artifact ``name`` ("<stage>/<file>" or a bare "<file>": the newest of that name). */
export function artifactPath(jobId, name) {
  const encoded = String(name).split("/").map(encodeURIComponent).join("/");
  return `/v1/jobs/${encodeURIComponent(jobId)}/artifacts/${encoded}`;
}

/** One artifact's bytes, following a redirect to a presigned URL when the store is S3. */
export async function fetchArtifact(jobId, name) {
  const response = await fetch(artifactPath(jobId, name), { headers: authHeaders() });
  if (!response.ok) throw new ApiError(response.status, `${name}: HTTP ${response.status}`);
  return response.blob();
}
