/** Wiring: views (Speak, Takes, Library, Samples), URL routing, file drops, kiosk mode, test hook. */
import "./style.css";
import { fetchHealth, fetchIdleMotion, fetchSampleMotion } from "./api";
import { IDLE_SAMPLE, idleLoop } from "./idle";
import { parseMotion } from "./motionJson";
import { CharacterPicker, characterFromSearch, choiceLabel } from "./characterPicker";
import { el, errorText, messenger } from "./dom";
import { kioskOptions } from "./kiosk";
import { KioskMode } from "./kioskMode";
import { LibraryPanel } from "./libraryPanel";
import { LivePanel } from "./livePanel";
import { SamplesPanel } from "./samplesPanel";
import { canonicalSkeleton } from "./skeleton";
import { playingLabel, playingSample, playingTake, playingUnit, samePlaying, type Playing } from "./playing";
import { SpeakPanel } from "./speakPanel";
import { TakesView } from "./takesView";
import { installTestHook } from "./testHook";
import { Timeline } from "./timeline";
import { classifyFile, enableWindowDrop } from "./upload";
import { Viewer } from "./viewer";

const showMessage = messenger(el("message"));
const viewer = new Viewer();
const timeline = new Timeline(el("timeline"));
timeline.onSeek = (t) => {
  viewer.onUserInput?.();
  viewer.transport.seek(t);
};

/** Every load takes a token; a response that arrives after a newer choice is dropped. */
let loadToken = 0;
const nextToken = () => {
  const mine = ++loadToken;
  return () => mine === loadToken;
};

const kiosk = kioskOptions(location.search);
const samples = new SamplesPanel(viewer, showMessage, nextToken);
const library = new LibraryPanel(viewer, showMessage, nextToken);
const speak = new SpeakPanel(viewer, timeline, showMessage, nextToken, kiosk.enabled ? kiosk.maxRecordSeconds : 60);
const takeList = new TakesView(showMessage, () => speak.current?.id ?? null);
speak.onTakeChanged = (take) => takeList.merge(take);
takeList.onOpen = (id) => void speak.open(id);
takeList.onDeleted = (id) => {
  if (speak.current?.id === id) speak.clear();
};
const live = new LivePanel(viewer, speak, showMessage);
const kioskMode = kiosk.enabled ? new KioskMode(viewer, speak, kiosk, kiosk.live ? live : null) : null;

let shown: Playing | null = null;
viewer.onFrame = (time, playing) => {
  live.frame();
  timeline.update(time, playing);
  kioskMode?.frame(time);
  if (samePlaying(viewer.playing, shown)) return;
  // Something else plays now: mark it in the lists, and drop what belonged to the last one.
  shown = viewer.playing;
  if (shown?.kind !== "library") library.hideCard();
  if (shown?.kind !== "take" && speak.current) speak.clear();
  samples.markActive();
  library.markActive();
  takeList.render();
};

// ---- views --------------------------------------------------------------------------

const VIEWS = ["speak", "takes", "library", "samples"] as const;
type View = (typeof VIEWS)[number];

function showView(view: View, updateUrl = true): void {
  for (const v of VIEWS) {
    el(`${v}-view`).hidden = v !== view;
    el(`show-${v}`).setAttribute("aria-pressed", String(v === view));
  }
  document.body.dataset.view = view;
  if (view === "library") void library.loadList();
  if (view === "takes") void takeList.refresh();
  if (!updateUrl) return;
  const sample = playingSample(viewer.playing);
  const unit = library.activeUnitId();
  const hash =
    view === "library"
      ? unit ? `#library=${encodeURIComponent(unit)}` : "#library"
      : view === "samples"
        ? sample ? `#sample=${encodeURIComponent(sample)}` : "#samples"
        : speak.current ? `#take=${encodeURIComponent(speak.current.id)}` : view === "takes" ? "#takes" : "";
  history.replaceState(null, "", hash || location.pathname + location.search);
}
for (const v of VIEWS) el(`show-${v}`).addEventListener("click", () => showView(v));

/** `#sample=<id>`, `#library`, `#library=<unit id>`, `#take=<id>`, `#takes`, `#samples`. */
function loadFromHash(): void {
  const params = new URLSearchParams(location.hash.slice(1));
  const unitId = params.get("library");
  if (unitId !== null) {
    showView("library", false);
    if (unitId && unitId !== playingUnit(viewer.playing)) void library.open(unitId);
    return;
  }
  const takeId = params.get("take");
  if (takeId !== null) {
    showView(params.has("takes") ? "takes" : "speak", false);
    if (takeId && takeId !== playingTake(viewer.playing)) void speak.open(takeId);
    return;
  }
  if (params.has("takes")) return showView("takes", false);
  const wanted = params.get("sample");
  if (wanted !== null || params.has("samples")) showView("samples", false);
  const sample = wanted && wanted !== playingSample(viewer.playing) ? samples.find(wanted) : undefined;
  if (sample) void samples.load(sample);
}
window.addEventListener("hashchange", loadFromHash);

// ---- characters, and files chosen or dropped anywhere ------------------------------------

const characters = new CharacterPicker(viewer, showMessage);
// The GLB download carries the character on the stage when the server has it, else the canonical skeleton.
speak.glbAvatar = () => (characters.current.kind === "bundled" ? characters.current.id : "canonical");

function openFile(file: File): void {
  const kind = classifyFile(file.name, file.type);
  if (kind === "bvh" || kind === "motion-json") void samples.loadFile(file);
  else if (kind === "avatar") void characters.openOwn(file);
  else void speak.upload(file); // audio, or a clear "not an audio file" message
}
enableWindowDrop(el("drop-hint"), openFile);

// ---- start ----------------------------------------------------------------------------


installTestHook({
  state: () => {
    const s = viewer.player.state;
    const audio = viewer.transport.audio;
    return {
      time: s.time,
      frame: s.frame,
      playing: viewer.transport.playing,
      sampleId: playingLabel(viewer.playing),
      numFrames: s.numFrames,
      takeId: playingTake(viewer.playing),
      audioTime: audio ? audio.currentTime : null,
      audioPaused: audio ? audio.paused : null,
      renderCount: viewer.renderCount,
      firstFrameAt: viewer.firstFrameAt,
      kiosk: kioskMode?.state ?? null,
      avatarJoints: viewer.avatarJoints,
      character: choiceLabel(characters.current),
      idle: viewer.idling,
      pixelRatio: viewer.stage.pixelRatio,
      live: live.state,
    };
  },
  live: () => live.report(),
  jointWorldPosition: (name) => viewer.mannequin.jointWorldPosition(name),
  samplePose: (t) => viewer.sampleAt(t),
  avatarJointWorldPosition: (name) => viewer.avatarJointWorldPosition(name),
  lookAt: (name, distance) => viewer.lookAtJoint(name, distance),
});

/**
 * The idle loop from the real speaker's capture where the server has the data folder, else from
 * the generator's calm motion (/api/idle), which the app always ships: never the T-pose. The
 * capture comes first: the generator's idle holds the arms out from the body (docs: its card).
 */
async function loadIdle(): Promise<void> {
  for (const source of [() => fetchSampleMotion(IDLE_SAMPLE), () => fetchIdleMotion()]) {
    try {
      viewer.setIdle(idleLoop(parseMotion(await source(), canonicalSkeleton), canonicalSkeleton));
      return;
    } catch (e) {
      console.info(`no idle loop from this source: ${errorText(e)}`);
    }
  }
}

async function init(): Promise<void> {
  const status = el("server-status");
  fetchHealth()
    .then((h) => {
      status.textContent = `server ${h.version || h.status}`;
      status.dataset.ok = "true";
    })
    .catch(() => {
      status.textContent = "server offline";
      status.dataset.ok = "false";
    });
  if (!kiosk.enabled) void takeList.refresh();
  void characters.choose(characterFromSearch(location.search));
  void loadIdle();
  await samples.init();
  if (!kiosk.enabled) loadFromHash();
  // `?live=1`: straight into live mode (the browser may want a click first: the status says so).
  if (!kiosk.enabled && new URLSearchParams(location.search).get("live") === "1") {
    showView("speak");
    await live.start();
  }
}
void init();
