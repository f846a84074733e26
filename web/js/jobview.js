// The job view: follows one job's event stream and draws its stages, previews, errors, 3D result and downloads.

import { artifactPath, baseName, cancelJob, fetchArtifact, getJob, listArtifacts } from "./api.js";
import {
  applyEvent, elapsedSeconds, formatSeconds, GONE_STATES, modelFromJob, secondsLeft, TERMINAL_STATES, waitingText,
} from "./progress.js";
import { followEvents } from "./sse.js";
import { PatternView } from "./patternview.js";
import { saveBlob, saveUrl } from "./save.js";
import { mtlTextureNames, storedZip } from "./zip.js";

const byId = (id) => document.getElementById(id);
const IMAGE_NAME = /\.(png|jpe?g|webp|gif)$/i;
const BODY_ARTIFACT = /^body.*\.glb$/i;
const DRAPED_ARTIFACT = "draped.glb"; // pipeline/drape: the draped garment and the body, one node each
const MOTION_ARTIFACT = "animation.glb"; // pipeline/drape: both through the motion, as morph-target frames
// pipeline/splats: the same Gaussians twice; the viewer loads the compressed one (a fifth of the bytes).
const SPLAT_ARTIFACTS = ["gaussians.spz", "gaussians.ply"];
const CAPTURE_ARTIFACT = /^capture.*\.(spz|ply)$/i; // the user's own capture, when the job was guided by one
const TOGGLES = ["texture", "normals", "wireframe", "openings", "body", "motion", "capture"];
const DISPLAYS = ["mesh", "splats", "both"];

export class JobView {
  /** @param {{onStateChange: (job: object) => void}} hooks */
  constructor({ onStateChange }) {
    this.onStateChange = onStateChange;
    this.section = byId("job-view");
    this.stream = null;
    this.model = null;
    this.viewer = null;
    this.resultShownFor = null;
    this.artifacts = [];
    this.previewUrls = [];
    this.opening = 0; // counts open() calls: an answer for a job no longer shown is dropped
    this.clock = setInterval(() => this.renderTimes(), 1000);
    this.pattern = new PatternView(byId("pattern-view"));
    byId("cancel-button").addEventListener("click", () => this.cancel());
    const reportFailure = (error) => {
      byId("download-note").textContent = `Download failed: ${error.message}`;
    };
    byId("download-glb").addEventListener("click", () => this.download("garment.glb").catch(reportFailure));
    byId("download-ply").addEventListener("click", () => this.download("gaussians.ply").catch(reportFailure));
    byId("download-spz").addEventListener("click", () => this.download("gaussians.spz").catch(reportFailure));
    byId("download-obj").addEventListener("click", () => this.downloadObjZip().catch(reportFailure));
    for (const name of TOGGLES) {
      byId(`toggle-${name}`).addEventListener("change", (event) => this.viewer?.setFlag(name, event.target.checked));
    }
    for (const mode of DISPLAYS) {
      byId(`display-${mode}`).addEventListener("change", (event) => {
        if (event.target.checked) this.viewer?.setDisplay(mode);
      });
    }
  }

  /** Show job ``jobId``: its record now, then every event of its stream (replayed from the start). */
  async open(jobId) {
    this.close();
    const opening = ++this.opening;
    this.section.hidden = false;
    this.resetDom();
    let job;
    try {
      job = await getJob(jobId);
    } catch (error) {
      if (opening !== this.opening) return;
      this.showError({ message: error.status === 404 ? `No job ${jobId} for this key.` : error.message });
      return;
    }
    if (opening !== this.opening) return; // another job was opened meanwhile
    this.model = modelFromJob(job);
    this.renderAll();
    this.follow(jobId, "");
  }

  follow(jobId, lastEventId) {
    this.stream = followEvents(`/v1/jobs/${encodeURIComponent(jobId)}/events`, {
      lastEventId,
      onEvent: (event) => this.onEvent(jobId, event),
      onEnd: () => this.onStreamEnd(jobId),
      onError: (error) => this.showError({ message: `Lost the progress stream: ${error.message}` }),
    });
  }

  close() {
    this.opening += 1;
    this.stream?.stop();
    this.stream = null;
    this.model = null;
    this.resultShownFor = null;
  }

  onEvent(jobId, event) {
    if (!this.model || this.model.id !== jobId) return;
    let data = {};
    try {
      data = event.data ? JSON.parse(event.data) : {};
    } catch {
      data = { message: event.data };
    }
    const before = this.model.state;
    applyEvent(this.model, event.event, data);
    if (event.event === "preview" || data.type === "preview") {
      this.addPreview(data.artifact ?? data.name, data.stage, data.file);
    }
    this.renderAll();
    if (before !== this.model.state) this.onStateChange({ id: jobId, state: this.model.state });
  }

  // The server closes the stream when the job ends; read the record once more so the view ends on its final word.
  async onStreamEnd(jobId) {
    if (!this.model || this.model.id !== jobId) return;
    const job = await getJob(jobId).catch(() => null);
    if (!job || !this.model || this.model.id !== jobId) return;
    if (!TERMINAL_STATES.has(job.state)) {
      this.follow(jobId, this.stream?.lastEventId ?? "");
      return;
    }
    applyEvent(this.model, "state", { state: job.state, error: job.error, progress: job.progress });
    this.renderAll();
    this.onStateChange(job);
  }

  async cancel() {
    if (!this.model) return;
    byId("cancel-button").disabled = true;
    try {
      await cancelJob(this.model.id);
    } catch (error) {
      this.showError({ message: `Cancel failed: ${error.message}` });
      byId("cancel-button").disabled = false;
    }
  }

  resetDom() {
    for (const url of this.previewUrls) URL.revokeObjectURL(url);
    this.previewUrls = [];
    byId("cancel-button").disabled = false;
    byId("job-title").textContent = "Job";
    byId("job-prompt").textContent = "";
    byId("stage-list").replaceChildren();
    byId("previews").replaceChildren();
    byId("previews-empty").hidden = false;
    byId("job-error").hidden = true;
    byId("opening-legend").replaceChildren();
    byId("viewer-info").textContent = "";
    byId("viewer").dataset.state = "empty";
    for (const key of ["vertices", "openings", "splats", "capture"]) delete byId("viewer").dataset[key];
    byId("viewer-note").textContent = "The garment appears here when the export stage has written it.";
    byId("viewer-toggles").disabled = true;
    for (const id of ["download-glb", "download-obj", "download-ply", "download-spz"]) byId(id).disabled = true;
    byId("download-note").textContent = "";
    byId("result-block").hidden = true;
    byId("result-pending").hidden = false;
    this.pattern.reset();
    this.viewer?.clearGarment();
    this.viewer?.render();
    this.artifacts = [];
  }

  renderAll() {
    const m = this.model;
    if (!m) return;
    byId("job-title").textContent = `Job ${m.id.slice(0, 8)}`;
    byId("job-prompt").textContent = m.prompt ? `“${m.prompt}”` : "";
    const badge = byId("job-state");
    badge.textContent = m.state;
    badge.dataset.state = m.state;
    byId("cancel-button").hidden = TERMINAL_STATES.has(m.state);
    const overall = byId("overall-progress");
    overall.value = m.overall;
    overall.setAttribute("aria-valuetext", `${Math.round(m.overall * 100)}%`);
    byId("job-stage-line").textContent = stageLine(m);
    const running = m.state === "running" ? m.stages.find((s) => s.name === m.current) : null;
    byId("job-stage-message").textContent = running?.message ?? "";
    this.renderStages();
    this.renderTimes();
    if (GONE_STATES.has(m.state)) {
      byId("result-block").hidden = true;  // its downloads answer 410 now
      this.showError({ message: "its files were removed from the server" }, m.state);
    } else if (m.state === "failed" || m.state === "canceled") {
      this.showError(m.error ?? { message: `The job was ${m.state}.` }, m.state);
    } else {
      byId("job-error").hidden = true;
    }
    byId("result-pending").hidden = TERMINAL_STATES.has(m.state);
    if (m.state === "succeeded" && this.resultShownFor !== m.id) {
      byId("result-block").hidden = false;
      this.resultShownFor = m.id;
      this.showResult(m.id);
    }
  }

  renderStages() {
    const list = byId("stage-list");
    const rows = this.model.stages.map((stage) => {
      const row = document.createElement("li");
      row.dataset.stage = stage.name;
      row.dataset.status = stage.status;
      const name = document.createElement("span");
      name.className = "stage-name";
      name.textContent = stage.name;
      const bar = document.createElement("progress");
      bar.max = 1;
      bar.value = stage.progress;
      bar.setAttribute("aria-label", `${stage.name} progress`);
      const time = document.createElement("span");
      time.className = "stage-time";
      time.textContent = stageTime(stage);
      row.append(name, bar, time);
      return row;
    });
    list.replaceChildren(...rows);
  }

  renderTimes() {
    const m = this.model;
    if (!m) return;
    byId("job-elapsed").textContent = `elapsed ${formatSeconds(elapsedSeconds(m))}`;
    const left = secondsLeft(m);
    byId("job-eta").textContent =
      m.state === "succeeded" ? "done" : left === null ? "time left unknown" : `about ${formatSeconds(left)} left`;
    byId("job-queue").textContent =
      m.waiting && m.queuePosition !== null ? ` · position ${m.queuePosition} in the ${m.waiting.stage} queue`
        : m.state === "queued" && m.queuePosition !== null ? ` · position ${m.queuePosition} in the queue` : "";
  }

  showError(error, state = "failed") {
    const box = byId("job-error");
    box.hidden = false;
    box.querySelector("h3").textContent = ERROR_HEADINGS[state] ?? "The job failed";
    const where = error.stage ? ` (stage ${error.stage})` : "";
    const code = error.code ? `${error.code}: ` : "";
    byId("job-error-text").textContent = `${code}${error.message ?? "no reason given"}${where}`;
  }

  // One figure per stage and file: a stage that re-announces a file (a progressive preview, or the final file
  // after its snapshot on reload) updates that figure in place.
  async addPreview(artifact, stage, file = baseName(artifact)) {
    if (!artifact || !IMAGE_NAME.test(file)) return;
    const jobId = this.model.id;
    const key = `${stage ?? ""}/${file}`;
    const gallery = byId("previews");
    let figure = [...gallery.children].find((f) => f.dataset.key === key);
    if (figure?.dataset.artifact === artifact) return;
    if (!figure) {
      figure = document.createElement("figure");
      figure.dataset.key = key;
      const img = document.createElement("img");
      img.alt = `${stage ? `${stage}: ` : ""}${file}`;
      const caption = document.createElement("figcaption");
      caption.textContent = img.alt;
      figure.append(img, caption);
      gallery.append(figure);
      byId("previews-empty").hidden = true;
    }
    figure.dataset.artifact = artifact;
    const img = figure.querySelector("img");
    try {
      const url = URL.createObjectURL(await fetchArtifact(jobId, artifact));
      this.previewUrls.push(url);
      // A newer snapshot may have landed while this one loaded; keep the newest.
      if (figure.dataset.artifact === artifact) img.src = url;
    } catch (error) {
      figure.querySelector("figcaption").textContent = `${img.alt} (could not load: ${error.message})`;
    }
  }

  async showResult(jobId) {
    try {
      this.artifacts = await listArtifacts(jobId);
    } catch (error) {
      byId("download-note").textContent = `Could not list the files: ${error.message}`;
      return;
    }
    // Preview snapshots are stored too (as "preview-<n>-<file>"); downloads use the final files only.
    this.artifacts = this.artifacts.filter((a) => !a.preview);
    const names = new Set(this.artifacts.map((a) => a.name));
    byId("download-glb").disabled = !names.has("garment.glb");
    byId("download-obj").disabled = !names.has("garment.obj");
    byId("download-ply").disabled = !names.has("gaussians.ply");
    byId("download-spz").disabled = !names.has("gaussians.spz");
    const missing = ["garment.glb", "garment.obj", "gaussians.ply"].filter((n) => !names.has(n));
    byId("download-note").textContent = missing.length ? `Not made by this job: ${missing.join(", ")}.` : "";
    const finalPreview = this.artifacts.find((a) => a.name === "preview.png");
    if (finalPreview) this.addPreview(finalPreview.key, finalPreview.key.split("/")[0], "preview.png");
    this.pattern.show(jobId, this.artifacts); // beside the garment, loaded alongside it; reports its own errors
    const splats = this.artifacts.find((a) => a.name === SPLAT_ARTIFACTS[0]) ??
      this.artifacts.find((a) => a.name === SPLAT_ARTIFACTS[1]);
    const capture = this.artifacts.find((a) => CAPTURE_ARTIFACT.test(a.name));
    if (names.has("garment.glb") || splats || capture) await this.showGarment(jobId, { splats, capture });
  }

  /**
   * The 3D view: the garment GLB (when the job made one) with its body and motion, and the job's splats and
   * capture (when it has them) behind the mesh / splats / both choice.
   */
  async showGarment(jobId, { splats = null, capture = null } = {}) {
    const container = byId("viewer");
    const note = byId("viewer-note");
    try {
      if (!this.viewer) {
        const { GarmentViewer } = await import("./viewer.js");
        this.viewer = new GarmentViewer(byId("viewer-canvas"));
      }
    } catch (error) {
      note.textContent = `3D view unavailable in this browser (${error.message}); the downloads still work.`;
      return;
    }
    const hasMesh = this.artifacts.some((a) => a.name === "garment.glb");
    note.textContent = hasMesh ? "Loading the garment..." : "Loading the splats...";
    try {
      const info = hasMesh
        ? await this.viewer.showGarment(await (await fetchArtifact(jobId, "garment.glb")).arrayBuffer())
        : { vertices: 0, triangles: 0, openings: [], hasBody: false, hasTexture: false, garment: null };
      if (this.model?.id !== jobId) return;
      const bodyArtifact =
        this.artifacts.find((a) => BODY_ARTIFACT.test(a.name)) ??
        this.artifacts.find((a) => a.name === DRAPED_ARTIFACT);
      if (!info.hasBody && bodyArtifact) {
        await this.viewer.showBody(await (await fetchArtifact(jobId, bodyArtifact.key)).arrayBuffer());
        info.hasBody = true;
      }
      const motionArtifact = this.artifacts.find((a) => a.name === MOTION_ARTIFACT);
      const motionSeconds = motionArtifact
        ? await this.viewer.loadMotion(await (await fetchArtifact(jobId, motionArtifact.key)).arrayBuffer())
        : 0;
      const counts = await this.showSplats(jobId, { splats, capture });
      if (this.model?.id !== jobId) return;
      this.syncToggles({ body: info.hasBody, motion: motionSeconds > 0, texture: info.hasTexture,
                         capture: counts.capture > 0 });
      this.syncDisplay({ mesh: hasMesh, splats: counts.gaussians + counts.capture > 0 });
      const kind = [info.garment?.category, info.garment?.material].filter(Boolean).join(", ");
      const splatText = [counts.gaussians ? `${counts.gaussians} Gaussians` : "",
                         counts.capture ? `a capture of ${counts.capture} Gaussians` : ""].filter(Boolean).join(", ");
      byId("viewer-info").textContent =
        `${kind ? `${kind}: ` : ""}` +
        (hasMesh
          ? `${info.vertices} vertices, ${Math.round(info.triangles)} triangles, ${info.openings.length} openings`
          : "no mesh in this job's files") +
        (splatText ? ` · ${splatText}` : "") +
        (info.hasBody ? "" : " · no body model in this job's files, so the body toggle is off");
      this.renderLegend(info.openings);
      container.dataset.vertices = String(info.vertices);
      container.dataset.openings = String(info.openings.length);
      container.dataset.splats = String(counts.gaussians);
      container.dataset.capture = String(counts.capture);
      container.dataset.state = "ready";
    } catch (error) {
      note.textContent = `Could not show the garment: ${error.message}`;
      container.dataset.state = "error";
    }
  }

  /** Load the job's splat files into the viewer; a file Spark cannot read leaves a note, not a broken view. */
  async showSplats(jobId, { splats, capture }) {
    const counts = { gaussians: 0, capture: 0 };
    const loads = [["gaussians", splats], ["capture", capture]].filter(([, artifact]) => artifact);
    for (const [name, artifact] of loads) {
      try {
        const bytes = await (await fetchArtifact(jobId, artifact.key)).arrayBuffer();
        if (this.model?.id !== jobId) return counts;
        counts[name] = (await this.viewer.showSplats(name, bytes, artifact.name)).count;
      } catch (error) {
        byId("download-note").textContent = `Could not show ${artifact.name}: ${error.message}`;
      }
    }
    return counts;
  }

  // Mesh is the first choice when there is one; a job with splats only shows them. A choice the job has no data
  // for is disabled, with the reason as its tooltip.
  syncDisplay(present) {
    const usable = { mesh: present.mesh, splats: present.splats, both: present.mesh && present.splats };
    const reasons = { mesh: "This job made no mesh", splats: "This job has no Gaussian splats",
                      both: "This job lacks a mesh or splats" };
    let chosen = DISPLAYS.find((mode) => byId(`display-${mode}`).checked && usable[mode]);
    chosen ??= present.mesh ? "mesh" : "splats";
    for (const mode of DISPLAYS) {
      const radio = byId(`display-${mode}`);
      radio.disabled = !usable[mode];
      radio.checked = mode === chosen;
      radio.parentElement.title = usable[mode] ? "" : reasons[mode];
    }
    this.viewer.setDisplay(chosen);
  }

  // A toggle whose data the job lacks stays visible but disabled, with the reason as its tooltip.
  syncToggles(present) {
    byId("viewer-toggles").disabled = false;
    const reasons = {
      body: "This job has no body model to show",
      motion: "This job was not draped, so there is no motion to play",
      texture: "This garment has a plain colour, no texture image",
      capture: "This job was not guided by a capture",
    };
    for (const [name, reason] of Object.entries(reasons)) {
      const box = byId(`toggle-${name}`);
      box.disabled = !present[name];
      // A texture toggle keeps its "on" while disabled: the garment shows its colour either way. A capture is
      // shown whenever the job has one.
      if (name === "capture") box.checked = present[name];
      else if (name !== "texture") box.checked = present[name] && box.checked;
      box.parentElement.title = present[name] ? "" : reason;
    }
    for (const name of TOGGLES) this.viewer.setFlag(name, byId(`toggle-${name}`).checked);
  }

  renderLegend(openings) {
    const items = openings.map(({ label, colour }) => {
      const item = document.createElement("li");
      const swatch = document.createElement("span");
      swatch.className = "swatch";
      swatch.style.background = colour;
      item.append(swatch, label);
      return item;
    });
    byId("opening-legend").replaceChildren(...items);
  }

  async download(name) {
    let blob;
    try {
      blob = await fetchArtifact(this.model.id, name);
    } catch (error) {
      if (!(error instanceof TypeError)) throw error;
      // A network-level refusal, e.g. an S3 presigned redirect without CORS: a plain link follows redirects.
      saveUrl(artifactPath(this.model.id, name), name);
      return;
    }
    saveBlob(blob, name);
  }

  // garment.obj with its .mtl and every texture the .mtl names, as one zip the cloth tools can open.
  async downloadObjZip() {
    const jobId = this.model.id;
    // Preview snapshots are stored too (as "preview-<n>-<file>"); downloads use the final files only.
    this.artifacts = this.artifacts.filter((a) => !a.preview);
    const names = new Set(this.artifacts.map((a) => a.name));
    const wanted = ["garment.obj"];
    if (names.has("garment.mtl")) {
      wanted.push("garment.mtl");
      const mtl = await (await fetchArtifact(jobId, "garment.mtl")).text();
      for (const texture of mtlTextureNames(mtl)) if (names.has(baseName(texture))) wanted.push(baseName(texture));
    }
    const files = [];
    for (const name of new Set(wanted)) {
      files.push({ name, bytes: new Uint8Array(await (await fetchArtifact(jobId, name)).arrayBuffer()) });
    }
    saveBlob(new Blob([storedZip(files)], { type: "application/zip" }), "garment-obj.zip");
  }
}

function stageTime(stage) {
  if (stage.seconds !== null) return formatSeconds(stage.seconds);
  if (stage.status === "waiting") return "waiting";
  return stage.status === "running" ? `${Math.round(stage.progress * 100)}%` : "";
}

const ERROR_HEADINGS = {
  canceled: "The job was canceled", deleted: "The job was deleted", expired: "The job has expired",
};

function stageLine(m) {
  if (m.waiting && !TERMINAL_STATES.has(m.state)) return waitingText(m.waiting);
  if (m.state === "queued") return "Queued";
  if (m.state === "running") {
    const at = m.stages.findIndex((s) => s.name === m.current);
    const of = at >= 0 ? ` (${at + 1} of ${m.stages.length})` : "";
    return m.current ? `Stage ${m.current}${of}` : "Starting";
  }
  if (m.state === "succeeded") return "Finished";
  return { canceled: "Canceled", deleted: "Deleted", expired: "Expired" }[m.state] ?? "Failed";
}
