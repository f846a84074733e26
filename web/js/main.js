// Page wiring: the prompt form, the job list and the route (#/jobs/<id>), so a reload reopens the same job.

import { apiKey, createJob, getChoices, listJobs, setApiKey } from "./api.js";
import { JobView } from "./jobview.js";

const byId = (id) => document.getElementById(id);
const LIST_REFRESH_MS = 5000;

const jobView = new JobView({ onStateChange: () => refreshJobs() });

function currentJobId() {
  const match = /^#\/jobs\/([^/?#]+)$/.exec(location.hash);
  return match ? decodeURIComponent(match[1]) : null;
}

function route() {
  const jobId = currentJobId();
  if (jobId) {
    jobView.open(jobId);
  } else {
    jobView.close();
    byId("job-view").hidden = true;
  }
  markCurrent();
}

function markCurrent() {
  const jobId = currentJobId();
  for (const link of byId("job-list").querySelectorAll("a")) {
    link.setAttribute("aria-current", String(link.dataset.jobId === jobId));
  }
}

async function refreshJobs() {
  let jobs;
  try {
    jobs = await listJobs();
  } catch (error) {
    // The next refresh tries again; a failing list must not break the job view. Only a missing key needs the user.
    if (error.status === 401) {
      byId("jobs-empty").textContent = "This server needs an API key: enter it under “API key” above.";
      byId("jobs-empty").hidden = false;
    }
    return;
  }
  byId("jobs-empty").textContent = "No jobs yet.";
  const items = jobs.map((job) => {
    const item = document.createElement("li");
    const link = document.createElement("a");
    link.href = `#/jobs/${encodeURIComponent(job.id)}`;
    link.dataset.jobId = job.id;
    const prompt = document.createElement("span");
    prompt.className = "job-list-prompt";
    prompt.textContent = job.prompt ?? job.params?.prompt ?? job.id;
    const badge = document.createElement("span");
    badge.className = "badge";
    badge.dataset.state = job.state;
    badge.textContent = job.state;
    link.append(prompt, badge);
    item.append(link);
    return item;
  });
  byId("job-list").replaceChildren(...items);
  byId("jobs-empty").hidden = items.length > 0;
  markCurrent();
}

function readSeed() {
  const text = byId("seed").value.trim();
  if (!text) return null;
  const seed = Number(text);
  if (!Number.isInteger(seed) || seed < 0 || seed > 2147483647) {
    throw Object.assign(new Error("seed: expected a whole number from 0 to 2147483647"), { field: "seed" });
  }
  return seed;
}

function showFormError(message, field) {
  const box = byId("form-error");
  box.textContent = message;
  box.hidden = !message;
  // The server names "options.until" for the stage select.
  const fieldIds = { "options.until": "until", until: "until" };
  field = fieldIds[field] ?? field;
  for (const id of ["prompt", "seed", "preset", "until"]) {
    byId(id).setAttribute("aria-invalid", String(id === field));
  }
  if (field && byId(field)) byId(field).focus();
}

async function submit(event) {
  event.preventDefault();
  const button = byId("submit-button");
  const prompt = byId("prompt").value.trim();
  try {
    if (!prompt) {
      throw Object.assign(new Error("prompt: describe the garment, e.g. “a blue linen shirt”"), { field: "prompt" });
    }
    const seed = readSeed();
    showFormError("", null);
    button.disabled = true;
    const job = await createJob({ prompt, seed, preset: byId("preset").value, until: byId("until").value });
    location.hash = `#/jobs/${encodeURIComponent(job.id)}`;
    // Keyboard and screen-reader users land on the job they just started (it must be shown to take focus).
    byId("job-view").hidden = false;
    byId("job-view").focus();
    refreshJobs();
  } catch (error) {
    showFormError(error.message, error.field ?? null);
  } finally {
    button.disabled = false;
  }
}

function replaceOptions(select, entries, selected) {
  const options = entries.map(([value, label]) => {
    const option = document.createElement("option");
    option.value = value;
    option.textContent = label;
    option.selected = value === selected;
    return option;
  });
  select.replaceChildren(...options);
}

// The form offers what this server accepts; the choices written in index.html stay if it cannot say.
async function loadChoices() {
  let choices;
  try {
    choices = await getChoices();
  } catch {
    return;
  }
  const presets = choices.presets.map((name, i) => [name, i === 0 ? `${name} (fastest)` : name]);
  replaceOptions(byId("preset"), presets, choices.default_preset);
  const stages = [["", "run every stage"], ...choices.until_stages.map((name) => [name, name])];
  replaceOptions(byId("until"), stages, "");
}

byId("job-form").addEventListener("submit", submit);
// Ctrl+Enter in the prompt box submits, as in most chat-style inputs.
byId("prompt").addEventListener("keydown", (event) => {
  if (event.key === "Enter" && (event.ctrlKey || event.metaKey)) byId("job-form").requestSubmit();
});
byId("api-key").value = apiKey();
byId("key-form").addEventListener("submit", (event) => {
  event.preventDefault();
  byId("api-key").dispatchEvent(new Event("change"));
});
byId("api-key").addEventListener("change", (event) => {
  setApiKey(event.target.value.trim());
  refreshJobs();
  route();
});
window.addEventListener("hashchange", route);
setInterval(() => {
  if (!document.hidden) refreshJobs();
}, LIST_REFRESH_MS);

loadChoices();
refreshJobs();
route();
