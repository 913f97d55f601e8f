/**
 * Kiosk mode's screen: the one big button over the stage, its phases, the idle reset. With a
 * `LivePanel` the button runs a live session (the character moves while the visitor speaks,
 * then back to idle); without, the record flow (record, wait, the take plays once).
 */
import { el } from "./dom";
import type { LivePanel } from "./livePanel";
import type { LiveState } from "./liveReport";
import { IdleTimer, KIOSK_LABELS, type KioskOptions, type KioskPhase } from "./kiosk";
import { playingTake } from "./playing";
import { STAGE_LABELS } from "./progress";
import { spanAt, takeSpans, type Span } from "./timeline";
import type { SpeakPanel } from "./speakPanel";
import type { Viewer } from "./viewer";

export class KioskMode {
  private phase: KioskPhase = "ready";
  private readonly idle: IdleTimer;
  private readonly ui = {
    root: el<HTMLElement>("kiosk"),
    button: el<HTMLButtonElement>("kiosk-button"),
    title: el<HTMLSpanElement>("kiosk-title"),
    hint: el<HTMLSpanElement>("kiosk-hint"),
    bar: el<HTMLDivElement>("kiosk-progress"),
    fill: el<HTMLDivElement>("kiosk-progress-fill"),
    caption: el<HTMLParagraphElement>("kiosk-caption"),
  };
  /** The take's words under the stage, the one being spoken highlighted. */
  private words: Span[] = [];
  private wordEls: HTMLSpanElement[] = [];
  private shownWord = -1;

  constructor(
    private readonly viewer: Viewer,
    private readonly takes: SpeakPanel,
    private readonly opts: KioskOptions,
    private readonly live: LivePanel | null = null,
  ) {
    this.idle = new IdleTimer(opts.idleSeconds * 1000);
    el<HTMLInputElement>("style").value = opts.style;
    document.body.classList.add("kiosk");
    this.ui.root.hidden = false;
    viewer.setLoop(false);
    viewer.defaultFraming = "kiosk";
    viewer.frameCurrent();
    this.ui.button.addEventListener("click", () => void this.press());
    for (const type of ["pointerdown", "keydown", "wheel"] as const) window.addEventListener(type, () => this.idle.poke(), { passive: true });
    viewer.onUserInput = () => this.idle.poke();
    takes.onProgress = (p) => {
      if (p && this.phase === "recording") this.set("working"); // the recording went up
      if (this.phase !== "working") return;
      this.ui.fill.style.width = `${((p?.fraction ?? 1) * 100).toFixed(1)}%`;
      if (p?.stage) this.ui.hint.textContent = `${STAGE_LABELS[p.stage]}…`;
    };
    takes.onTakeShown = () => this.setCaption();
    takes.audio.addEventListener("ended", () => {
      if (this.phase === "playing") this.set("finished");
    });
    if (live) {
      live.onState = (state, text) => this.liveState(state, text);
      live.onWords = (words) => (this.ui.caption.textContent = words.slice(-12).map((w) => w.word).join(" "));
    }
    window.setInterval(() => this.checkIdle(), 500);
    this.set("ready");
  }

  get state(): KioskPhase {
    return this.phase;
  }

  private set(phase: KioskPhase): void {
    this.phase = phase;
    const ui = this.ui;
    ui.root.dataset.phase = phase;
    ui.title.textContent = KIOSK_LABELS[phase].title;
    ui.hint.textContent = KIOSK_LABELS[phase].hint;
    ui.button.setAttribute("aria-label", KIOSK_LABELS[phase].title);
    ui.button.disabled = phase === "working" || phase === "stopping";
    ui.bar.hidden = phase !== "working";
    if (phase === "working") ui.fill.style.width = "0%";
    // The reset countdown runs once the take has played.
    if (phase === "finished") this.idle.arm();
    else this.idle.disarm();
  }

  private async press(): Promise<void> {
    this.idle.poke();
    // Full screen needs a user gesture: the first press gives one. Refusal (headless, iframe) is fine.
    if (!document.fullscreenElement) document.documentElement.requestFullscreen?.().catch(() => undefined);
    if (this.live) return this.pressLive(this.live);
    if (this.phase === "recording") return this.takes.toggleRecording();
    if (this.phase === "working") return;
    this.reset();
    this.set("recording");
    // Resolves once the recording was submitted and the take shown (or it failed).
    await this.takes.toggleRecording();
    if (this.takes.current && playingTake(this.viewer.playing) === this.takes.current.id) this.set("playing");
    else this.set("ready");
  }

  private async pressLive(live: LivePanel): Promise<void> {
    if (this.phase === "live" || this.phase === "connecting") return live.stop();
    if (this.phase === "stopping") return;
    this.reset();
    await live.start({ openTake: false, maxSeconds: this.opts.maxRecordSeconds });
  }

  /** The live session's state as the kiosk's phase; a failure goes back to the start, saying why. */
  private liveState(state: LiveState, text: string): void {
    if (state === "connecting" || state === "live" || state === "stopping") return this.set(state);
    if (state === "failed") {
      this.set("ready");
      this.ui.hint.textContent = text;
      return;
    }
    this.set("finished");
  }

  private setCaption(): void {
    const m = this.viewer.player.current;
    this.words = m ? takeSpans(m.words, []) : [];
    this.wordEls = this.words.map((w) => {
      const s = document.createElement("span");
      s.textContent = w.label;
      return s;
    });
    this.ui.caption.replaceChildren(...this.wordEls.flatMap((s, i) => (i ? [document.createTextNode(" "), s] : [s])));
    this.shownWord = -1;
  }

  /** Every frame: highlight the word at the audio's time. */
  frame(time: number): void {
    if (!this.words.length) return;
    const w = spanAt(this.words, time);
    if (w === this.shownWord) return;
    this.wordEls[this.shownWord]?.classList.remove("current");
    this.wordEls[w]?.classList.add("current");
    this.shownWord = w;
  }

  private checkIdle(): void {
    const left = this.idle.remaining();
    if (this.phase === "finished" && left < 10) this.ui.hint.textContent = `Starting over in ${Math.ceil(left)} s`;
    if (!this.idle.due()) return;
    this.reset();
    this.set("ready");
  }

  /** Back to the start screen: nothing playing, rest pose. */
  private reset(): void {
    this.live?.abort();
    this.takes.cancelRecording();
    this.takes.clear();
    this.viewer.unload();
    this.words = [];
    this.wordEls = [];
    this.ui.caption.replaceChildren();
  }
}
