/** UI wiring: sample list, gesture library, BVH import, playback controls, keyboard, render loop. */
import "./style.css";
import * as THREE from "three";
import { fetchHealth, fetchLibrary, fetchLibraryMotion, fetchSampleMotion, fetchSamples, importBvh, type SampleInfo } from "./api";
import { filterUnits, groupByType, type LibraryUnit } from "./library";
import { enableRowKeys, renderUnitCard, renderUnitList } from "./libraryView";
import { Mannequin } from "./mannequin";
import { parseMotion, parseMotionText, type Motion } from "./motionJson";
import { Player } from "./player";
import { canonicalSkeleton } from "./skeleton";
import { filterSamples, formatTime, groupBySource } from "./sampleList";
import { fitBox, isUpperBody, motionBox, type Insets } from "./framing";
import { Stage, type ViewName } from "./stage";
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
  showSamples: el<HTMLButtonElement>("show-samples"),
  showLibrary: el<HTMLButtonElement>("show-library"),
  samplesView: el<HTMLElement>("samples-view"),
  libraryView: el<HTMLElement>("library-view"),
  libraryFilter: el<HTMLInputElement>("library-filter"),
  libraryCount: el<HTMLSpanElement>("library-count"),
  libraryList: el<HTMLElement>("library-list"),
  card: el<HTMLElement>("unit-card"),
  cardClose: el<HTMLButtonElement>("unit-card-close"),
  viewport: el<HTMLDivElement>("viewport"),
  nowPlaying: el<HTMLDivElement>("now-playing"),
  message: el<HTMLDivElement>("message"),
  controls: el<HTMLDivElement>("controls"),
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

const rootPos = new THREE.Vector3();
let samples: SampleInfo[] = [];
let currentId: string | null = null;
let currentTitle = "Rest pose";
/** The camera framing that suits what is playing ("gesture" for library units). */
let currentFraming: ViewName = "body";
/** For "gesture" framing: the box the upper body sweeps over the clip (x/z relative to the root). */
let currentBox: THREE.Box3 | null = null;
/** Bumped on every load so a slow response can't replace a newer choice. */
let loadToken = 0;

// ---- camera framing ------------------------------------------------------------------

/** Stage pixels under the overlays: title (or card) on top, controls below, card on the right. */
function stageInsets(): Insets {
  const v = ui.viewport.getBoundingClientRect();
  const bottom = Math.max(0, v.bottom - ui.controls.getBoundingClientRect().top);
  if (ui.card.hidden) return { top: Math.max(0, ui.nowPlaying.getBoundingClientRect().bottom - v.top), right: 0, bottom, left: 0 };
  const c = ui.card.getBoundingClientRect();
  // A side card (wide stage) takes a column; a full-width one (phone) takes the top.
  return c.width < v.width * 0.6 ? { top: 0, right: Math.max(0, v.right - c.left), bottom, left: 0 } : { top: Math.max(0, c.bottom - v.top), right: 0, bottom, left: 0 };
}

/** Put the camera where it shows what plays: the fitted gesture box, or a preset. */
function frameCurrent(): void {
  const root = mannequin.rootWorldPosition(rootPos);
  if (currentFraming !== "gesture" || !currentBox) return stage.frame(currentFraming, root);
  const box = currentBox.clone().translate(new THREE.Vector3(root.x, 0, root.z));
  const fit = fitBox(box, { fov: stage.camera.fov, ...stage.size, direction: stage.viewDirection("gesture"), insets: stageInsets(), minDistance: 150 });
  stage.place(fit, root);
}

// A stage that changes size (window, phone rotation) re-frames, unless the user placed the camera.
stage.onResize = () => {
  if (!stage.userMoved) frameCurrent();
};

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

function setMotion(motion: Motion, id: string, title: string, framing: ViewName = "body"): void {
  currentId = id;
  currentFraming = framing;
  currentBox = framing === "gesture" ? motionBox(motion, mannequin, isUpperBody) : null;
  currentTitle = `${title} · ${motion.numFrames} frames @ ${motion.fps} fps`;
  player.speed = Number(ui.speed.value);
  player.loop = ui.loop.checked;
  player.load(motion, true);
  ui.seek.max = String(motion.duration);
  ui.seek.step = String(1 / motion.fps / 4);
  ui.seek.disabled = ui.play.disabled = false;
  ui.nowPlaying.textContent = currentTitle;
  if (!id.startsWith("library:")) hideCard();
  // Re-frame for what plays now, unless the user has placed the camera.
  if (!stage.userMoved) frameCurrent();
  markActive();
  markActiveUnit();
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

function markCurrent(buttons: Iterable<HTMLButtonElement>, id: string | null): void {
  for (const b of buttons) {
    const active = b.dataset.id === id;
    b.classList.toggle("active", active);
    if (active) b.setAttribute("aria-current", "true");
    else b.removeAttribute("aria-current");
  }
}

function markActive(): void {
  markCurrent(ui.list.querySelectorAll<HTMLButtonElement>("button.sample"), currentId);
}

ui.list.addEventListener("click", (ev) => {
  const button = (ev.target as HTMLElement).closest<HTMLButtonElement>("button.sample");
  const sample = button && samples.find((s) => s.id === button.dataset.id);
  if (sample) void loadSample(sample);
});
ui.filter.addEventListener("input", renderList);
enableRowKeys(ui.filter, ui.list, "button.sample");

// ---- gesture library ------------------------------------------------------------------

let units: LibraryUnit[] = [];
let unitsRequest: Promise<void> | null = null;
/** Types the user opened while not filtering (groups start closed: 86 types, 784 units). */
const openTypes = new Set<string>();
const unitKey = (id: string) => `library:${id}`;

function activeUnitId(): string | null {
  return currentId?.startsWith("library:") ? currentId.slice("library:".length) : null;
}

function renderLibrary(): void {
  const query = ui.libraryFilter.value.trim();
  const shown = filterUnits(units, query);
  ui.libraryCount.textContent = shown.length === units.length ? `${units.length}` : `${shown.length} / ${units.length}`;
  const active = units.find((u) => u.id === activeUnitId());
  const open = new Set(openTypes);
  if (active) open.add(active.type);
  renderUnitList(ui.libraryList, groupByType(shown), {
    openAll: query !== "",
    openTypes: open,
    emptyText: units.length === 0 ? "No gesture units on the server." : "No gesture matches.",
  });
  markActiveUnit();
}

/** Scroll the list (only the list, not the page) to the playing unit. */
function scrollToActiveUnit(): void {
  const row = ui.libraryList.querySelector<HTMLElement>(".unit.active");
  if (!row) return;
  const list = ui.libraryList.getBoundingClientRect();
  const r = row.getBoundingClientRect();
  const header = 32; // the sticky group title
  if (r.top < list.top + header || r.bottom > list.bottom) ui.libraryList.scrollTop += r.top - list.top - header - 8;
}

function markActiveUnit(): void {
  markCurrent(ui.libraryList.querySelectorAll<HTMLButtonElement>("button.unit"), activeUnitId());
  const group = ui.libraryList.querySelector(".unit.active")?.closest("details");
  if (group) group.open = true; // the playing unit is always in view
}

/** Fetch the unit list once (on first use of the library view). */
function loadLibraryList(): Promise<void> {
  unitsRequest ??= fetchLibrary()
    .then((list) => void (units = list))
    .catch((e: unknown) => showMessage(`Could not list the gesture library: ${errorText(e)}`))
    .then(() => {
      renderLibrary();
      ui.libraryList.dataset.loaded = "true";
    });
  return unitsRequest;
}

function hideCard(): void {
  if (ui.card.hidden) return;
  ui.card.hidden = true;
  ui.card.closest(".stage")?.classList.remove("has-card");
  if (currentFraming === "gesture" && !stage.userMoved) frameCurrent(); // the card's room is free again
}

async function loadUnit(unit: LibraryUnit): Promise<void> {
  const token = ++loadToken;
  ui.nowPlaying.textContent = `Loading ${unit.id}…`;
  try {
    const motion = parseMotion(await fetchLibraryMotion(unit.id), canonicalSkeleton);
    if (token !== loadToken) return;
    renderUnitCard(ui.card, unit);
    ui.card.closest(".stage")?.classList.add("has-card");
    setMotion(motion, unitKey(unit.id), `library / ${unit.id}`, "gesture");
    history.replaceState(null, "", `#library=${encodeURIComponent(unit.id)}`);
  } catch (e) {
    if (token !== loadToken) return;
    ui.nowPlaying.textContent = currentTitle;
    showMessage(`Could not load ${unit.id}: ${errorText(e)}`);
  }
}

ui.libraryList.addEventListener("click", (ev) => {
  const button = (ev.target as HTMLElement).closest<HTMLButtonElement>("button.unit");
  const unit = button && units.find((u) => u.id === button.dataset.id);
  if (unit) void loadUnit(unit);
});
// Remember which groups the user opened; while filtering every group is open anyway.
ui.libraryList.addEventListener(
  "toggle",
  (ev) => {
    const d = ev.target;
    if (!(d instanceof HTMLDetailsElement) || !d.dataset.type || ui.libraryFilter.value.trim()) return;
    if (d.open) openTypes.add(d.dataset.type);
    else openTypes.delete(d.dataset.type);
  },
  true,
);
ui.libraryFilter.addEventListener("input", renderLibrary);
enableRowKeys(ui.libraryFilter, ui.libraryList, "button.unit");
ui.cardClose.addEventListener("click", hideCard);

// ---- Samples | Library switch ---------------------------------------------------------

type ListView = "samples" | "library";

function showView(view: ListView, updateUrl = true): void {
  const library = view === "library";
  ui.samplesView.hidden = library;
  ui.libraryView.hidden = !library;
  ui.showSamples.setAttribute("aria-pressed", String(!library));
  ui.showLibrary.setAttribute("aria-pressed", String(library));
  document.body.dataset.view = view;
  if (library) void loadLibraryList();
  if (updateUrl) {
    const unit = activeUnitId();
    const hash = library ? (unit ? `#library=${encodeURIComponent(unit)}` : "#library") : currentId && !currentId.includes(":") ? `#sample=${encodeURIComponent(currentId)}` : "";
    history.replaceState(null, "", hash || location.pathname);
  }
}

ui.showSamples.addEventListener("click", () => showView("samples"));
ui.showLibrary.addEventListener("click", () => showView("library"));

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

/** `#sample=<id>` links straight to a sample, `#library` to the gesture library, `#library=<id>` to a unit. */
function loadFromHash(): void {
  const params = new URLSearchParams(location.hash.slice(1));
  const unitId = params.get("library");
  if (unitId !== null) {
    showView("library", false);
    if (!unitId || unitKey(unitId) === currentId) return;
    void loadLibraryList().then(() => {
      const unit = units.find((u) => u.id === unitId);
      if (!unit) return showMessage(`No gesture unit ${unitId}`);
      // A link to a unit the filter hides clears the filter.
      if (!filterUnits([unit], ui.libraryFilter.value).length) {
        ui.libraryFilter.value = "";
        renderLibrary();
      }
      void loadUnit(unit).then(scrollToActiveUnit);
    });
    return;
  }
  const wanted = params.get("sample");
  if (wanted !== null) showView("samples", false);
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
  } else if (ev.key === "f" || ev.key === "F") {
    frameCurrent();
  } else if (ev.key === "Escape" && !ui.card.hidden) {
    hideCard();
  }
});

// ---- render loop ----------------------------------------------------------------------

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
