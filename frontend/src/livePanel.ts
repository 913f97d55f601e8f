/**
 * The Live button and its status line (Speak view; kiosk mode drives the same object): starts
 * a `LiveSession`, puts its `LivePlayer` on the stage once the first frame is due, says where
 * the session stands, and opens the saved take (history, replay, BVH/JSON) when it is over.
 */
import { el, type ShowMessage } from "./dom";
import { filePlaying } from "./playing";
import { ENVELOPE_BLOCK, LiveSession } from "./liveSession";
import type { LiveReport, LiveState } from "./liveReport";
import { liveStatusText, type EndText, type LiveWord } from "./liveProtocol";
import { Recorder } from "./recorder";
import type { SpeakPanel } from "./speakPanel";
import type { Viewer } from "./viewer";

/** Words shown under the status while live. */
const WORDS_SHOWN = 14;

export interface LiveStartOptions {
  /** Open the saved take on the stage when the session is over (kiosk mode: no, back to idle). */
  readonly openTake?: boolean;
  /** Stop by itself after this many seconds (kiosk `?max=`). */
  readonly maxSeconds?: number;
}

export class LivePanel {
  private session: LiveSession | null = null;
  private onStage = false;
  private opts: LiveStartOptions = {};
  private stopTimer: number | undefined;
  private lastStatus = "";
  /** Called on every state change with the status text (kiosk mode). */
  onState: ((state: LiveState, text: string) => void) | null = null;
  /** Called when new words were recognised. */
  onWords: ((words: readonly LiveWord[]) => void) | null = null;
  private readonly ui = {
    button: el<HTMLButtonElement>("live"),
    label: el<HTMLSpanElement>("live-label"),
    status: el<HTMLParagraphElement>("live-status"),
    words: el<HTMLParagraphElement>("live-words"),
    record: el<HTMLButtonElement>("record"),
  };

  constructor(
    private readonly viewer: Viewer,
    private readonly speak: SpeakPanel,
    private readonly showMessage: ShowMessage,
  ) {
    if (!LiveSession.supported) {
      this.ui.button.disabled = true;
      this.ui.label.textContent = "No live mode";
      // Browsers hide the microphone and AudioWorklet from pages not on https (or localhost).
      this.ui.button.title = window.isSecureContext
        ? "This browser cannot stream the microphone (no AudioWorklet or WebSocket)"
        : "Live mode needs the page on https (or localhost): the browser keeps the microphone from it";
    }
    this.ui.button.addEventListener("click", () => void this.toggle());
  }

  get state(): LiveState | null {
    return this.session?.state ?? null;
  }

  get active(): boolean {
    return this.session !== null && !this.session.over;
  }

  async toggle(): Promise<void> {
    if (this.active) return this.stop();
    return this.start();
  }

  async start(opts: LiveStartOptions = {}): Promise<void> {
    if (this.active) return;
    if (this.speak.busy) return this.showMessage("A take is still being made", "info");
    if (this.speak.recording) return this.showMessage("Stop the recording first", "info");
    this.opts = opts;
    this.onStage = false;
    const style = el<HTMLInputElement>("style").value;
    const session = new LiveSession(
      { style, seed: 0, save: true },
      {
        onState: (state) => this.stateChanged(state),
        onWords: (words) => this.wordsChanged(words),
        onEnd: (text, takeId) => void this.ended(text, takeId),
      },
    );
    this.session = session;
    this.ui.words.textContent = "";
    if (opts.maxSeconds !== undefined) this.stopTimer = window.setTimeout(() => this.stop(), opts.maxSeconds * 1000);
    await session.start();
  }

  stop(): void {
    window.clearTimeout(this.stopTimer);
    this.session?.stop();
  }

  /** End at once, without waiting for the take (kiosk reset). */
  abort(): void {
    window.clearTimeout(this.stopTimer);
    this.session?.abort();
    this.leaveStage();
  }

  /** After every frame the viewer drew: the live motion on the stage once due, its frame logged, the status. */
  frame(): void {
    const s = this.session;
    const player = s?.player;
    if (!s || !player) return;
    if (!this.onStage && !s.over && player.pick() !== null) {
      this.speak.clear();
      this.viewer.load(player.motion, filePlaying("json", "live"), "Live", { autoplay: false });
      this.viewer.transport.attach(player);
      this.viewer.status(`Live · ${player.format.delaySeconds.toFixed(1)} s behind the voice`);
      this.onStage = true;
    }
    if (this.onStage && this.viewer.transport.audio === player) player.rendered();
    if (s.state === "live") this.setStatus(this.statusText(s.state));
  }

  report(): LiveReport | null {
    const s = this.session;
    if (!s) return null;
    const f = s.player?.format;
    return {
      state: s.state, session: s.session, fps: f?.fps ?? null, delaySeconds: f?.delaySeconds ?? null, maxSeconds: s.maxSeconds,
      takeId: s.takeId, text: this.ui.status.textContent ?? "", samplesSent: s.samplesSent, badMessages: s.badMessages,
      words: s.words.map((w) => w.word), envelopeBlock: ENVELOPE_BLOCK, envelope: s.envelope, envelopeAt: s.envelopeAt,
      frames: s.player?.stats ?? null, inputLatencyMs: s.inputLatencyMs, startedAt: s.startedAt, readyAt: s.readyAt, now: performance.now(),
    };
  }

  private statusText(state: LiveState): string {
    const s = this.session;
    return liveStatusText(state, { seconds: s?.seconds ?? 0, delay: s?.player?.format.delaySeconds ?? null, max: s?.maxSeconds ?? null });
  }

  private setStatus(text: string, kind: "done" | "error" | null = null): void {
    if (text === this.lastStatus) return;
    this.lastStatus = text;
    this.ui.status.textContent = text;
    this.ui.status.hidden = false;
    if (kind) this.ui.status.dataset.kind = kind;
    else delete this.ui.status.dataset.kind;
  }

  private stateChanged(state: LiveState): void {
    const ui = this.ui;
    const running = state === "connecting" || state === "live" || state === "stopping";
    document.body.dataset.live = state;
    ui.status.dataset.state = state;
    ui.button.setAttribute("aria-pressed", String(running));
    ui.button.classList.toggle("on", running);
    ui.button.disabled = state === "stopping";
    ui.label.textContent = state === "connecting" ? "Cancel" : state === "live" ? "Stop live" : state === "stopping" ? "Saving…" : "Live";
    ui.record.disabled = running || !Recorder.supported;
    if (running) this.setStatus(this.statusText(state));
    if (state === "live") this.viewer.status("Live · waiting for the first frames…");
    this.onState?.(state, this.lastStatus);
  }

  private wordsChanged(words: readonly LiveWord[]): void {
    this.ui.words.textContent = words.slice(-WORDS_SHOWN).map((w) => w.word).join(" ");
    this.onWords?.(words);
  }

  private async ended(text: EndText, takeId: string | null): Promise<void> {
    window.clearTimeout(this.stopTimer);
    this.setStatus(text.text, text.kind);
    if (text.kind === "error") this.showMessage(text.text);
    this.onState?.(this.session?.state ?? "ended", text.text);
    if (takeId && this.opts.openTake !== false) {
      await this.speak.open(takeId); // on the stage, in the history, its downloads in the result card
      this.onStage = false;
    } else {
      this.leaveStage();
    }
  }

  /** Back to the idle loop if the live motion is still what the stage shows. */
  private leaveStage(): void {
    if (this.onStage && this.session?.player && this.viewer.transport.audio === this.session.player) this.viewer.unload();
    this.onStage = false;
  }
}
