/**
 * The Speak view: record or upload speech, style and gamma, the job's progress, the result
 * (automatic gamma, re-run, downloads), and showing a take on the stage. The history of takes
 * is `TakesView`; it hears of every take this panel makes through `onTakeChanged`.
 */
import { el, errorText, type ShowMessage } from "./dom";
import { parseMotion, type Motion } from "./motionJson";
import { takePlaying } from "./playing";
import { STAGE_LABELS, STAGES, stageStates, type ProgressUpdate } from "./progress";
import { Recorder, type Recording } from "./recorder";
import { TakeStream } from "./streamPlayer";
import { canonicalSkeleton } from "./skeleton";
import { createTake, fetchTake, fetchTakeAudio, fetchTakeMotion, takeGlbUrl, takeUrl, type Take, type TakeRequest } from "./takesApi";
import { recordTake } from "./videoExport";
import type { Timeline } from "./timeline";
import { takeSpans } from "./timeline";
import { AUDIO_ACCEPT, uploadProblem } from "./upload";
import type { Viewer } from "./viewer";
import { formatTime } from "./sampleList";

export const STYLE_EXAMPLES = ["happy", "excited", "like a confident teacher", "tired", "angry", "shy", "like an old man", "theatrical"];

/** Wait for the audio element to know its duration (or give up after `ms`). */
function metadata(audio: HTMLAudioElement, ms = 5000): Promise<void> {
  if (audio.readyState >= HTMLMediaElement.HAVE_METADATA) return Promise.resolve();
  return new Promise((resolve, reject) => {
    const timer = window.setTimeout(resolve, ms);
    audio.addEventListener("loadedmetadata", () => (window.clearTimeout(timer), resolve()), { once: true });
    audio.addEventListener("error", () => (window.clearTimeout(timer), reject(new Error("the browser could not read the take's audio"))), { once: true });
  });
}

export class SpeakPanel {
  /** The take on the stage. */
  current: Take | null = null;
  private audioUrl: string | null = null;
  private readonly recorder: Recorder;
  /** The job being followed (one at a time), null when idle. */
  private job: object | null = null;
  private levelRaf = 0;
  readonly audio: HTMLAudioElement;
  /** Called on every progress update of the running job, and with null when it ends. */
  onProgress: ((update: ProgressUpdate | null) => void) | null = null;
  /** Called when a take's first frame is on the way (after the motion and audio arrived). */
  onTakeShown: ((take: Take) => void) | null = null;
  /** The character the GLB download is for: a bundled id, or "canonical". */
  glbAvatar: () => string = () => "canonical";
  /** Called when a take this panel made changed (created, finished, failed) or another one went on the stage. */
  onTakeChanged: ((take: Take) => void) | null = null;
  private readonly ui = {
    record: el<HTMLButtonElement>("record"),
    recordLabel: el<HTMLSpanElement>("record-label"),
    audioInput: el<HTMLInputElement>("audio-input"),
    style: el<HTMLInputElement>("style"),
    chips: el<HTMLDivElement>("style-chips"),
    transcript: el<HTMLTextAreaElement>("transcript"),
    progress: el<HTMLElement>("progress"),
    progressFill: el<HTMLDivElement>("progress-fill"),
    progressLabel: el<HTMLSpanElement>("progress-label"),
    stages: el<HTMLOListElement>("progress-stages"),
    result: el<HTMLElement>("result"),
    gammaAuto: el<HTMLSpanElement>("gamma-auto"),
    takeStyle: el<HTMLSpanElement>("take-style"),
    asrNotice: el<HTMLParagraphElement>("asr-notice"),
    gamma: el<HTMLInputElement>("gamma"),
    gammaValue: el<HTMLOutputElement>("gamma-value"),
    rerun: el<HTMLButtonElement>("rerun"),
    downloadBvh: el<HTMLAnchorElement>("download-bvh"),
    downloadJson: el<HTMLAnchorElement>("download-json"),
    downloadGlb: el<HTMLAnchorElement>("download-glb"),
    downloadVideo: el<HTMLButtonElement>("download-video"),
    videoProgress: el<HTMLElement>("video-progress"),
    videoFill: el<HTMLDivElement>("video-progress-fill"),
    videoLabel: el<HTMLSpanElement>("video-progress-label"),
  };

  constructor(
    private readonly viewer: Viewer,
    private readonly timeline: Timeline,
    private readonly showMessage: ShowMessage,
    private readonly nextToken: () => () => boolean,
    maxRecordSeconds = 60,
  ) {
    this.audio = el<HTMLAudioElement>("take-audio");
    this.recorder = new Recorder(maxRecordSeconds);
    const ui = this.ui;
    ui.audioInput.accept = AUDIO_ACCEPT;
    ui.audioInput.addEventListener("change", () => {
      const file = ui.audioInput.files?.[0];
      if (file) void this.upload(file);
      ui.audioInput.value = "";
    });
    ui.record.disabled = !Recorder.supported;
    if (!Recorder.supported) ui.recordLabel.textContent = "No microphone";
    ui.record.addEventListener("click", () => void this.toggleRecording());
    for (const text of STYLE_EXAMPLES) {
      const chip = document.createElement("button");
      chip.type = "button";
      chip.className = "chip";
      chip.textContent = text;
      chip.addEventListener("click", () => {
        ui.style.value = text;
        ui.style.focus();
      });
      ui.chips.appendChild(chip);
    }
    const stageFrag = document.createDocumentFragment();
    for (const s of STAGES) {
      const li = document.createElement("li");
      li.dataset.stage = s;
      li.dataset.state = "pending";
      li.textContent = STAGE_LABELS[s];
      stageFrag.appendChild(li);
    }
    ui.stages.replaceChildren(stageFrag);
    ui.gamma.addEventListener("input", () => (ui.gammaValue.textContent = Number(ui.gamma.value).toFixed(2)));
    ui.rerun.addEventListener("click", () => void this.rerun());
    // The character may change after the take is shown: the link is made when it is followed.
    ui.downloadGlb.addEventListener("click", () => {
      if (this.current) ui.downloadGlb.href = takeGlbUrl(this.current.id, this.glbAvatar());
    });
    ui.downloadVideo.addEventListener("click", () => void this.downloadVideo());
    this.viewer.transport.onPlayError = () => this.showMessage("Press play (or Space) to hear the take", "info");
  }

  get busy(): boolean {
    return this.job !== null;
  }

  get recording(): boolean {
    return this.recorder.recording;
  }

  // ---- input -----------------------------------------------------------------------------

  async toggleRecording(): Promise<void> {
    if (this.recorder.recording) return this.recorder.stop();
    if (this.busy) return this.showMessage("A take is still being made", "info");
    let done: Promise<Recording>;
    try {
      ({ done } = await this.recorder.start());
    } catch (e) {
      return this.showMessage(`Could not record: ${errorText(e)}`);
    }
    this.ui.record.setAttribute("aria-pressed", "true");
    this.ui.record.classList.add("recording");
    const meter = () => {
      this.ui.record.style.setProperty("--level", this.recorder.level().toFixed(3));
      this.ui.recordLabel.textContent = `Stop · ${formatTime(this.recorder.elapsed)}`;
      if (this.recorder.recording) this.levelRaf = requestAnimationFrame(meter);
    };
    meter();
    try {
      const rec = await done;
      await this.submit({ audio: rec.blob, filename: rec.filename });
    } catch (e) {
      this.showMessage(`Recording failed: ${errorText(e)}`);
    } finally {
      cancelAnimationFrame(this.levelRaf);
      this.ui.record.setAttribute("aria-pressed", "false");
      this.ui.record.classList.remove("recording");
      this.ui.record.style.setProperty("--level", "0");
      this.ui.recordLabel.textContent = "Record";
    }
  }

  /** Throw a running recording away (kiosk reset). */
  cancelRecording(): void {
    this.recorder.cancel();
  }

  async upload(file: File): Promise<Take | null> {
    const problem = uploadProblem(file);
    if (problem) {
      this.showMessage(problem);
      return null;
    }
    return this.submit({ audio: file, filename: file.name });
  }

  /** POST the speech with the panel's style, transcript (and gamma, for a re-run) and follow the job; plays the take when done. */
  async submit(req: Omit<TakeRequest, "style" | "transcript"> & { style?: string; transcript?: string }): Promise<Take | null> {
    if (this.busy) {
      this.showMessage("A take is still being made", "info");
      return null;
    }
    const job = {};
    this.job = job;
    this.showProgress({ status: "queued", stage: null, fraction: 0, stageFraction: null });
    this.viewer.waitForTake(true); // until its first motion arrives (TakeStream)
    try {
      const take = await createTake({ ...req, style: req.style ?? this.ui.style.value, transcript: req.transcript ?? this.ui.transcript.value });
      this.onTakeChanged?.(take);
      // The take plays while it is made (streamPlayer.ts); the finished take then goes on from there.
      const stream = new TakeStream(take, this.viewer, this.audio, (blob) => this.setAudio(blob));
      const final = await stream.follow((p) => this.showProgress(p)).finally(() => stream.stop());
      this.onTakeChanged?.(final);
      if (final.status === "failed") throw new Error(final.error ?? "the take failed");
      if (final.status !== "done") throw new Error(`the take is still ${final.status}`);
      this.showProgress({ status: "done", stage: "save", fraction: 1, stageFraction: 1 });
      await this.show(final, stream.position());
      return final;
    } catch (e) {
      this.showMessage(`Could not make the take: ${errorText(e)}`);
      this.ui.progress.dataset.state = "failed";
      return null;
    } finally {
      this.viewer.waitForTake(false);
      if (this.job === job) this.job = null;
      this.onProgress?.(null);
    }
  }

  private showProgress(p: ProgressUpdate): void {
    const ui = this.ui;
    ui.progress.hidden = false;
    ui.progress.dataset.state = p.status;
    ui.progressFill.style.width = `${(p.fraction * 100).toFixed(1)}%`;
    ui.progress.setAttribute("aria-valuenow", String(Math.round(p.fraction * 100)));
    const states = stageStates(p.stage, p.status === "done");
    for (const li of ui.stages.querySelectorAll<HTMLLIElement>("li")) li.dataset.state = states[li.dataset.stage as keyof typeof states] ?? "pending";
    ui.progressLabel.textContent =
      p.status === "done" ? "Done" : p.status === "queued" || !p.stage ? "Waiting…" : `${STAGE_LABELS[p.stage]}… ${Math.round(p.fraction * 100)}%`;
    this.onProgress?.(p);
  }

  // ---- showing a take --------------------------------------------------------------------

  /** Open a take of the history (or a `#take=` link). */
  async open(id: string): Promise<void> {
    try {
      const take = await fetchTake(id);
      if (take.status !== "done") return this.showMessage(`That take is ${take.status}`, "info");
      await this.show(take);
    } catch (e) {
      this.showMessage(`Could not open the take: ${errorText(e)}`);
    }
  }

  /** The take's speech in the audio element, ready to play. */
  private async setAudio(blob: Blob): Promise<void> {
    if (this.audioUrl) URL.revokeObjectURL(this.audioUrl);
    this.audioUrl = URL.createObjectURL(blob);
    this.audio.src = this.audioUrl;
    await metadata(this.audio);
  }

  /** Put a take on the stage; `resume`: it was streamed and plays on from there (its audio is loaded). */
  private async show(take: Take, resume: { time: number; playing: boolean } | null = null): Promise<void> {
    const current = this.nextToken();
    if (!resume) this.viewer.status(`Loading ${take.filename}…`);
    const [doc, audio] = await Promise.all([fetchTakeMotion(take.id), resume ? null : fetchTakeAudio(take.id)]);
    if (!current()) return;
    const motion: Motion = parseMotion(doc, canonicalSkeleton);
    if (audio) await this.setAudio(audio);
    if (!current()) return;
    this.current = take;
    this.viewer.load(motion, takePlaying(take.id), take.filename, { audio: this.audio, autoplay: resume?.playing ?? true });
    if (resume) this.viewer.transport.seek(resume.time);
    this.timeline.set(Math.max(motion.duration, Number.isFinite(this.audio.duration) ? this.audio.duration : 0), takeSpans(motion.words, motion.segments));
    this.showResult(take, motion);
    this.onTakeChanged?.(take);
    history.replaceState(null, "", `${location.pathname}${location.search}#take=${encodeURIComponent(take.id)}`);
    this.onTakeShown?.(take);
  }

  private showResult(take: Take, motion: Motion): void {
    const ui = this.ui;
    const gamma = motion.gamma ?? take.gamma;
    ui.result.hidden = false;
    ui.result.dataset.takeId = take.id;
    ui.gammaAuto.textContent =
      gamma === null ? "γ —" : take.gammaRequested === null ? `automatic γ ${gamma.toFixed(2)}` : `γ ${gamma.toFixed(2)} (chosen)`;
    // gamma blends the styled and the unstyled denoiser outputs: the lower, the stronger the style.
    ui.takeStyle.textContent = take.style ? `“${take.style}”${take.invertedPrompt ? `, away from “${take.invertedPrompt}”` : ""}` : "no style given";
    // Set by the recogniser for speech in another language: "semantic gestures work for English speech; ...".
    const notice = typeof motion.meta.notice === "string" ? motion.meta.notice : "";
    ui.asrNotice.textContent = notice ? `Language “${String(motion.meta.language)}”: ${notice}.` : "";
    ui.asrNotice.hidden = !notice;
    ui.gamma.value = String(gamma ?? 0);
    ui.gammaValue.textContent = Number(ui.gamma.value).toFixed(2);
    const base = take.filename.replace(/\.[^.]+$/, "") || take.id;
    ui.downloadBvh.href = takeUrl(take.id, "/bvh");
    ui.downloadBvh.download = `${base}.bvh`;
    ui.downloadJson.href = takeUrl(take.id, "/motion");
    ui.downloadJson.download = `${base}.json`;
    ui.downloadGlb.href = takeGlbUrl(take.id, this.glbAvatar());
    ui.downloadGlb.download = `${base}.glb`;
  }

  /** Record the stage and the speech while the take plays once, then hand the .webm over. */
  private async downloadVideo(): Promise<void> {
    const take = this.current;
    const ui = this.ui;
    if (!take || ui.downloadVideo.disabled) return;
    ui.downloadVideo.disabled = true;
    ui.videoProgress.hidden = false;
    const loop = this.viewer.transport.loop;
    this.viewer.setLoop(false); // once through: the recording ends with the audio
    this.viewer.stage.pinPixelRatio(true); // one frame size for the whole video
    const show = (f: number) => {
      ui.videoFill.style.width = `${(f * 100).toFixed(1)}%`;
      ui.videoLabel.textContent = f < 1 ? `Recording video… ${Math.round(f * 100)}%` : "Video ready";
      ui.videoProgress.dataset.fraction = f.toFixed(3);
    };
    show(0);
    try {
      const blob = await recordTake({
        canvas: this.viewer.stage.renderer.domElement,
        audio: this.audio,
        playFromStart: () => {
          this.viewer.transport.seek(0);
          this.viewer.transport.play();
        },
        onProgress: show,
      });
      const a = document.createElement("a");
      a.href = URL.createObjectURL(blob);
      a.download = `${take.filename.replace(/\.[^.]+$/, "") || take.id}.webm`;
      a.click();
      window.setTimeout(() => URL.revokeObjectURL(a.href), 60_000);
    } catch (e) {
      this.showMessage(`Could not record the video: ${errorText(e)}`);
    } finally {
      this.viewer.setLoop(loop);
      this.viewer.stage.pinPixelRatio(false);
      ui.downloadVideo.disabled = false;
      window.setTimeout(() => (ui.videoProgress.hidden = true), 3000);
    }
  }

  /** Make the current take again with the slider's gamma (same speech, style, transcript and seed). */
  private async rerun(): Promise<void> {
    const take = this.current;
    if (!take) return;
    try {
      const audio = await fetchTakeAudio(take.id);
      await this.submit({
        audio,
        filename: take.filename.replace(/\.[^.]+$/, "") + ".wav",
        style: take.style,
        transcript: take.transcript ?? "",
        gamma: Number(this.ui.gamma.value),
        seed: take.seed,
      });
    } catch (e) {
      this.showMessage(`Could not re-run: ${errorText(e)}`);
    }
  }

  /** Nothing on the stage from the takes any more. */
  clear(): void {
    this.current = null;
    this.audio.pause();
    this.audio.removeAttribute("src");
    this.audio.load();
    if (this.audioUrl) URL.revokeObjectURL(this.audioUrl);
    this.audioUrl = null;
    this.ui.result.hidden = true;
    this.ui.progress.hidden = true;
    this.timeline.clear();
  }
}
