// The job's sewing pattern beside the 3D garment: pattern.svg drawn as an image (true-scale layout, scaled to fit)
// and the four pattern files (pipeline/pattern/export) to download. Self-contained: the job view calls show() when
// the job's files are listed and reset() when another job is opened.

import { fetchArtifact } from "./api.js";
import { saveBlob } from "./save.js";

/** File name -> button text, in the order the buttons appear. */
export const PATTERN_DOWNLOADS = [
  ["pattern.svg", "SVG"],
  ["pattern.pdf", "PDF (A4 tiles)"],
  ["pattern.dxf", "DXF (mm)"],
  ["pattern.json", "GarmentCode JSON"],
];

export class PatternView {
  /** @param {HTMLElement} root the pattern section: holds #pattern-image, #pattern-downloads, #pattern-note */
  constructor(root) {
    this.root = root;
    this.image = root.querySelector("#pattern-image");
    this.list = root.querySelector("#pattern-downloads");
    this.note = root.querySelector("#pattern-note");
    this.url = null;
    this.shownFor = 0; // counts show()/reset() calls: an answer for a job no longer shown is dropped
  }

  reset() {
    this.shownFor += 1;
    if (this.url) URL.revokeObjectURL(this.url);
    this.url = null;
    this.image.removeAttribute("src");
    this.image.hidden = true;
    this.list.replaceChildren();
    this.note.textContent = "";
    this.root.hidden = true;
  }

  /**
   * Show the pattern of job ``jobId`` if its files include one.
   * @param {string} jobId
   * @param {{name: string, key: string, preview: boolean}[]} artifacts the job's final files (api.js listArtifacts)
   * @returns {Promise<boolean>} whether the job has a pattern
   */
  async show(jobId, artifacts) {
    this.reset();
    const call = this.shownFor;
    const byName = new Map(artifacts.filter((a) => !a.preview).map((a) => [a.name, a]));
    const present = PATTERN_DOWNLOADS.filter(([name]) => byName.has(name));
    if (!present.length) return false;
    this.root.hidden = false;
    const items = present.map(([name, text]) => {
      const item = document.createElement("li");
      const button = document.createElement("button");
      button.type = "button";
      button.className = "secondary";
      button.textContent = text;
      button.dataset.file = name;
      button.addEventListener("click", () => this.download(jobId, byName.get(name).key, name));
      item.append(button);
      return item;
    });
    this.list.replaceChildren(...items);
    const svg = byName.get("pattern.svg");
    if (!svg) {
      this.note.textContent = "This job's pattern has no SVG drawing; its files are below.";
      return true;
    }
    try {
      // An SVG shown through <img> runs no script and loads nothing else, whatever it holds.
      const blob = await fetchArtifact(jobId, svg.key);
      if (call !== this.shownFor) return true;
      this.url = URL.createObjectURL(new Blob([await blob.arrayBuffer()], { type: "image/svg+xml" }));
      this.image.src = this.url;
      await this.image.decode();
      this.image.hidden = false;
      this.root.dataset.state = "ready";
    } catch (error) {
      if (call !== this.shownFor) return true;
      this.note.textContent = `Could not show the pattern: ${error.message}`;
      this.root.dataset.state = "error";
    }
    return true;
  }

  async download(jobId, key, name) {
    try {
      saveBlob(await fetchArtifact(jobId, key), name);
    } catch (error) {
      this.note.textContent = `Download failed: ${error.message}`;
    }
  }
}
