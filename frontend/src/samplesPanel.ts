/** The Samples view: the server's sample motions, filtered and grouped, and opening a .bvh / motion JSON. */
import { fetchSampleMotion, fetchSamples, importBvh, type SampleInfo } from "./api";
import { el, errorText, markCurrent, type ShowMessage } from "./dom";
import { enableRowKeys } from "./libraryView";
import { parseMotion, parseMotionText } from "./motionJson";
import { filterSamples, formatTime, groupBySource } from "./sampleList";
import { filePlaying, playingSample, samplePlaying } from "./playing";
import { canonicalSkeleton } from "./skeleton";
import type { Viewer } from "./viewer";

export class SamplesPanel {
  private samples: SampleInfo[] = [];
  private readonly ui = {
    filter: el<HTMLInputElement>("sample-filter"),
    count: el<HTMLSpanElement>("sample-count"),
    list: el<HTMLElement>("sample-list"),
    fileInput: el<HTMLInputElement>("bvh-input"),
  };

  constructor(
    private readonly viewer: Viewer,
    private readonly showMessage: ShowMessage,
    /** Bumped by every load, so a slow response can't replace a newer choice. */
    private readonly nextToken: () => () => boolean,
  ) {
    this.ui.list.addEventListener("click", (ev) => {
      const button = (ev.target as HTMLElement).closest<HTMLButtonElement>("button.sample");
      const sample = button && this.samples.find((s) => s.id === button.dataset.id);
      if (sample) void this.load(sample);
    });
    this.ui.filter.addEventListener("input", () => this.render());
    enableRowKeys(this.ui.filter, this.ui.list, "button.sample");
    this.ui.fileInput.addEventListener("change", () => {
      const file = this.ui.fileInput.files?.[0];
      if (file) void this.loadFile(file);
      this.ui.fileInput.value = "";
    });
  }

  async init(): Promise<void> {
    try {
      this.samples = await fetchSamples();
    } catch (e) {
      this.showMessage(`Could not list samples: ${errorText(e)}`);
    }
    this.render();
    this.ui.list.dataset.loaded = "true";
  }

  find(id: string): SampleInfo | undefined {
    return this.samples.find((s) => s.id === id);
  }

  render(): void {
    const { samples, ui } = this;
    const shown = filterSamples(samples, ui.filter.value);
    ui.count.textContent = shown.length === samples.length ? `${samples.length}` : `${shown.length} / ${samples.length}`;
    const frag = document.createDocumentFragment();
    for (const group of groupBySource(shown)) {
      const details = document.createElement("details");
      details.open = true;
      details.className = "group";
      details.dataset.source = group.source;
      const summary = document.createElement("summary");
      summary.innerHTML = `<span></span><span class="badge"></span>`;
      (summary.firstElementChild as HTMLElement).textContent = group.source;
      (summary.lastElementChild as HTMLElement).textContent = String(group.samples.length);
      details.appendChild(summary);
      const ul = document.createElement("ul");
      for (const s of group.samples) {
        const li = document.createElement("li");
        const button = document.createElement("button");
        button.type = "button";
        button.className = "sample";
        button.dataset.id = s.id;
        button.dataset.source = s.source;
        button.title = s.id;
        const name = document.createElement("span");
        name.className = "name";
        name.textContent = s.name;
        const info = document.createElement("span");
        info.className = "info";
        info.textContent = [s.style, formatTime(s.duration)].filter(Boolean).join(" · ");
        button.append(name, info);
        li.appendChild(button);
        ul.appendChild(li);
      }
      details.appendChild(ul);
      frag.appendChild(details);
    }
    if (shown.length === 0) {
      const p = document.createElement("p");
      p.className = "empty";
      p.textContent = samples.length === 0 ? "No samples on the server." : "No sample matches.";
      frag.appendChild(p);
    }
    ui.list.replaceChildren(frag);
    this.markActive();
  }

  markActive(): void {
    markCurrent(this.ui.list.querySelectorAll<HTMLButtonElement>("button.sample"), playingSample(this.viewer.playing));
  }

  async load(sample: SampleInfo): Promise<void> {
    const current = this.nextToken();
    this.viewer.status(`Loading ${sample.name}…`);
    try {
      const motion = parseMotion(await fetchSampleMotion(sample.id), canonicalSkeleton);
      if (!current()) return;
      this.viewer.load(motion, samplePlaying(sample.id), `${sample.source} / ${sample.name}`);
      history.replaceState(null, "", `#sample=${encodeURIComponent(sample.id)}`);
    } catch (e) {
      if (!current()) return;
      this.viewer.status(null);
      this.showMessage(`Could not load ${sample.name}: ${errorText(e)}`);
    }
  }

  /** A .bvh (retargeted by the server) or a local motion .json. */
  async loadFile(file: File): Promise<void> {
    const current = this.nextToken();
    const isJson = file.name.toLowerCase().endsWith(".json");
    this.viewer.status(`${isJson ? "Reading" : "Importing"} ${file.name}…`);
    try {
      const motion = isJson ? parseMotionText(await file.text(), canonicalSkeleton) : parseMotion(await importBvh(file, file.name), canonicalSkeleton);
      if (!current()) return;
      this.viewer.load(motion, filePlaying(isJson ? "json" : "bvh", file.name), file.name);
      history.replaceState(null, "", location.pathname + location.search);
    } catch (e) {
      if (!current()) return;
      this.viewer.status(null);
      this.showMessage(`Could not import ${file.name}: ${errorText(e)}`);
    }
  }
}
