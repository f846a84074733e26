// Page wiring: the prompt form, the job list and the route (#/jobs/<id>), so a reload reopens the same job.

import { apiKey, createCaptureJob, createJob, getChoices, listJobs, setApiKey } from "./api.js";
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

// A 422 names the option's path ("options.body.height"); the form's control for it has its own id.
const FIELD_IDS = {
  "options.until": "until",
  until: "until",
  "options.guidance": "guidance",
  guidance: "guidance",
  "options.motion": "motion",
  motion: "motion",
  "options.body.height": "body-height",
  height: "body-height",
  capture: "capture",
};
const FORM_FIELDS = ["prompt", "seed", "preset", "until", "guidance", "capture", "motion", "body-height"];

function showFormError(message, field) {
  const box = byId("form-error");
  box.textContent = message;
  box.hidden = !message;
  field = FIELD_IDS[field] ?? field;
  for (const id of FORM_FIELDS) {
    byId(id).setAttribute("aria-invalid", String(id === field));
  }
  if (field && byId(field)) byId(field).focus();
}

/** The job options the form describes (api/schemas.py JobOptions); a drape adds its motion and body height. */
function readOptions() {
  const options = { guidance: byId("guidance").value };
  if (byId("until").value) options.until = byId("until").value;
  if (byId("drape").checked) {
    options.drape = true;
    options.motion = byId("motion").value;
    options.body = { height: Number(byId("body-height").value) };
  }
  return options;
}

function showDrapeSettings() {
  const drape = byId("drape").checked;
  byId("drape-settings").hidden = !drape;
  byId("drape").setAttribute("aria-expanded", String(drape));
}

function showCaptureSettings() {
  byId("capture-settings").hidden = byId("guidance").value !== "capture";
}

function showBodyHeight() {
  byId("body-height-value").textContent = Number(byId("body-height").value).toFixed(2);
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
    const options = readOptions();
    let job;
    if (options.guidance === "capture") {
      const file = byId("capture").files[0];
      if (!file) {
        throw Object.assign(new Error("capture: choose your splat file (.ply or .spz)"), { field: "capture" });
      }
      job = await createCaptureJob({ prompt, seed, preset: byId("preset").value, options, file });
    } else {
      job = await createJob({ prompt, seed, preset: byId("preset").value, options });
    }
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
  if (choices.guidance?.length) {
    const guidance = choices.guidance.map((name, i) => [name, i === 0 ? `${name} (default)` : name]);
    replaceOptions(byId("guidance"), guidance, choices.guidance[0]);
    showCaptureSettings();
  }
  // Motion "pose" needs a pose (bone -> angles) the form has no editor for, so the form leaves it to the API.
  const motions = (choices.motions ?? []).filter((name) => name !== "pose");
  if (motions.length) {
    const selected = motions.includes(byId("motion").value) ? byId("motion").value : motions[0];
    replaceOptions(byId("motion"), motions.map((name) => [name, name.replaceAll("_", " ")]), selected);
  }
}

byId("job-form").addEventListener("submit", submit);
byId("drape").addEventListener("change", showDrapeSettings);
byId("guidance").addEventListener("change", showCaptureSettings);
byId("body-height").addEventListener("input", showBodyHeight);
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

// A reload may keep the checkbox's and slider's state: the page must show what will be sent.
showDrapeSettings();
showCaptureSettings();
showBodyHeight();
loadChoices();
refreshJobs();
route();
