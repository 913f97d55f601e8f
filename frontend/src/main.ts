/** UI wiring: sample list, BVH import, playback controls, keyboard, render loop. */
import "./style.css";
import * as THREE from "three";
import { fetchHealth, fetchSampleMotion, fetchSamples, importBvh, type SampleInfo } from "./api";
import { Mannequin } from "./mannequin";
import { parseMotion, parseMotionText, type Motion } from "./motionJson";
import { Player } from "./player";
import { canonicalSkeleton } from "./skeleton";
import { filterSamples, formatTime, groupBySource } from "./sampleList";
import { Stage } from "./stage";
import { installTestHook } from "./testHook";

function el<T extends HTMLElement>(id: string): T {
  const e = document.getElementById(id);
  if (!e) throw new Error(`missing #${id}`);
  return e as T;
}

const ui = {
  status: el<HTMLSpanElement>("server-status"),
  dropzone: el<HTMLLabelElement>("dropzone"),
  fileInput: el<HTMLInputElement>("bvh-input"),
  filter: el<HTMLInputElement>("sample-filter"),
  count: el<HTMLSpanElement>("sample-count"),
  list: el<HTMLElement>("sample-list"),
  viewport: el<HTMLDivElement>("viewport"),
  nowPlaying: el<HTMLDivElement>("now-playing"),
  message: el<HTMLDivElement>("message"),
  play: el<HTMLButtonElement>("play"),
  seek: el<HTMLInputElement>("seek"),
  time: el<HTMLOutputElement>("time"),
  speed: el<HTMLSelectElement>("speed"),
  loop: el<HTMLInputElement>("loop"),
  follow: el<HTMLInputElement>("follow"),
  dropHint: el<HTMLDivElement>("drop-hint"),
};

const stage = new Stage(ui.viewport);
const mannequin = new Mannequin(canonicalSkeleton);
stage.scene.add(mannequin.object);
const player = new Player(mannequin);

let samples: SampleInfo[] = [];
let currentId: string | null = null;
let currentTitle = "Rest pose";
/** Bumped on every load so a slow response can't replace a newer choice. */
let loadToken = 0;

// ---- messages -------------------------------------------------------------------------

let messageTimer: number | undefined;
function showMessage(text: string, kind: "error" | "info" = "error"): void {
  ui.message.textContent = text;
  ui.message.dataset.kind = kind;
  ui.message.hidden = false;
  window.clearTimeout(messageTimer);
  messageTimer = window.setTimeout(() => (ui.message.hidden = true), kind === "error" ? 8000 : 3000);
}

function errorText(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}

// ---- loading motions ------------------------------------------------------------------

function setMotion(motion: Motion, id: string, title: string): void {
  currentId = id;
  currentTitle = `${title} · ${motion.numFrames} frames @ ${motion.fps} fps`;
  player.speed = Number(ui.speed.value);
  player.loop = ui.loop.checked;
  player.load(motion, true);
  ui.seek.max = String(motion.duration);
  ui.seek.step = String(1 / motion.fps / 4);
  ui.seek.disabled = ui.play.disabled = false;
  ui.nowPlaying.textContent = currentTitle;
  markActive();
}

async function loadSample(sample: SampleInfo): Promise<void> {
  const token = ++loadToken;
  ui.nowPlaying.textContent = `Loading ${sample.name}…`;
  try {
    const motion = parseMotion(await fetchSampleMotion(sample.id), canonicalSkeleton);
    if (token !== loadToken) return;
    setMotion(motion, sample.id, `${sample.source} / ${sample.name}`);
    history.replaceState(null, "", `#sample=${encodeURIComponent(sample.id)}`);
  } catch (e) {
    if (token !== loadToken) return;
    ui.nowPlaying.textContent = currentTitle;
    showMessage(`Could not load ${sample.name}: ${errorText(e)}`);
  }
}

async function loadFile(file: File): Promise<void> {
  const token = ++loadToken;
  const isJson = file.name.toLowerCase().endsWith(".json");
  ui.nowPlaying.textContent = `${isJson ? "Reading" : "Importing"} ${file.name}…`;
  try {
    const motion = isJson
      ? parseMotionText(await file.text(), canonicalSkeleton)
      : parseMotion(await importBvh(file, file.name), canonicalSkeleton);
    if (token !== loadToken) return;
    setMotion(motion, `${isJson ? "file" : "bvh"}:${file.name}`, file.name);
    history.replaceState(null, "", location.pathname);
  } catch (e) {
    if (token !== loadToken) return;
    ui.nowPlaying.textContent = currentTitle;
    showMessage(`Could not import ${file.name}: ${errorText(e)}`);
  }
}

// ---- sample list ----------------------------------------------------------------------

function renderList(): void {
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
  markActive();
}

function markActive(): void {
  for (const b of ui.list.querySelectorAll<HTMLButtonElement>("button.sample")) {
    const active = b.dataset.id === currentId;
    b.classList.toggle("active", active);
    if (active) b.setAttribute("aria-current", "true");
    else b.removeAttribute("aria-current");
  }
}

ui.list.addEventListener("click", (ev) => {
  const button = (ev.target as HTMLElement).closest<HTMLButtonElement>("button.sample");
  const sample = button && samples.find((s) => s.id === button.dataset.id);
  if (sample) void loadSample(sample);
});
ui.filter.addEventListener("input", renderList);

async function init(): Promise<void> {
  fetchHealth()
    .then((h) => {
      ui.status.textContent = `server ${h.version || h.status}`;
      ui.status.dataset.ok = "true";
    })
    .catch(() => {
      ui.status.textContent = "server offline";
      ui.status.dataset.ok = "false";
    });
  try {
    samples = await fetchSamples();
  } catch (e) {
    showMessage(`Could not list samples: ${errorText(e)}`);
  }
  renderList();
  ui.list.dataset.loaded = "true";
  loadFromHash();
}

/** `#sample=<id>` links straight to a sample. */
function loadFromHash(): void {
  const wanted = new URLSearchParams(location.hash.slice(1)).get("sample");
  const sample = wanted && wanted !== currentId ? samples.find((s) => s.id === wanted) : undefined;
  if (sample) void loadSample(sample);
}
window.addEventListener("hashchange", loadFromHash);

// ---- files: input and drag & drop -----------------------------------------------------

ui.fileInput.addEventListener("change", () => {
  const file = ui.fileInput.files?.[0];
  if (file) void loadFile(file);
  ui.fileInput.value = "";
});

let dragDepth = 0;
window.addEventListener("dragenter", (ev) => {
  if (!ev.dataTransfer?.types.includes("Files")) return;
  dragDepth++;
  ui.dropHint.hidden = false;
});
window.addEventListener("dragleave", () => {
  dragDepth = Math.max(0, dragDepth - 1);
  if (dragDepth === 0) ui.dropHint.hidden = true;
});
window.addEventListener("dragover", (ev) => ev.preventDefault());
window.addEventListener("drop", (ev) => {
  ev.preventDefault();
  dragDepth = 0;
  ui.dropHint.hidden = true;
  const file = ev.dataTransfer?.files[0];
  if (file) void loadFile(file);
});

// ---- playback controls ----------------------------------------------------------------

let seeking = false;
let shownTime = -1;
let shownPlaying: boolean | null = null;
function updateControls(): void {
  const s = player.state;
  if (s.playing !== shownPlaying) {
    shownPlaying = s.playing;
    ui.play.classList.toggle("playing", s.playing);
    ui.play.setAttribute("aria-label", s.playing ? "Pause" : "Play");
  }
  if (s.time !== shownTime) {
    shownTime = s.time;
    if (document.activeElement !== ui.seek || !seeking) ui.seek.value = String(s.time);
    ui.time.textContent = `${formatTime(s.time)} / ${formatTime(s.duration)}`;
    ui.time.title = `frame ${s.frame + 1} of ${s.numFrames}`;
  }
}
player.onChange = updateControls;

ui.play.addEventListener("click", () => player.toggle());
ui.seek.addEventListener("pointerdown", () => (seeking = true));
ui.seek.addEventListener("pointerup", () => (seeking = false));
ui.seek.addEventListener("input", () => player.seek(Number(ui.seek.value)));
ui.speed.addEventListener("change", () => (player.speed = Number(ui.speed.value)));
ui.loop.addEventListener("change", () => (player.loop = ui.loop.checked));

window.addEventListener("keydown", (ev) => {
  const t = ev.target as HTMLElement;
  const typing = t instanceof HTMLInputElement && t.type !== "checkbox" && t.type !== "range";
  if (typing || t instanceof HTMLSelectElement || t instanceof HTMLTextAreaElement || ev.ctrlKey || ev.metaKey || ev.altKey) return;
  if (ev.key === " " || ev.code === "Space") {
    ev.preventDefault();
    player.toggle();
  } else if (ev.key === "ArrowRight" || ev.key === "ArrowLeft") {
    ev.preventDefault();
    player.step((ev.key === "ArrowRight" ? 1 : -1) * (ev.shiftKey ? 10 : 1));
  }
});

// ---- render loop ----------------------------------------------------------------------

const rootPos = new THREE.Vector3();
let last = performance.now();
stage.renderer.setAnimationLoop((now: number) => {
  // Clamp the step so a hidden tab doesn't jump ahead on its return.
  const dt = Math.min((now - last) / 1000, 0.1);
  last = now;
  player.tick(dt);
  if (ui.follow.checked) stage.follow(mannequin.rootWorldPosition(rootPos));
  stage.render();
});

installTestHook({
  state: () => {
    const s = player.state;
    return { time: s.time, frame: s.frame, playing: s.playing, sampleId: currentId, numFrames: s.numFrames };
  },
  jointWorldPosition: (name) => mannequin.jointWorldPosition(name),
});

updateControls();
void init();
