/**
 * The stage and its playback: the character (a skinned avatar, or the capsule mannequin) on
 * the three.js stage, the player, the transport that picks the clock, the control bar, the
 * keyboard and the render loop. The capsule mannequin is always posed (the test hook and the
 * camera read it) but hidden while an avatar stands in its place. With nothing loaded, the
 * idle loop (idle.ts) plays on the wall clock: the character never stands in the T-pose.
 */
import * as THREE from "three";
import type { Avatar } from "./avatar";
import { Transport } from "./clock";
import { el, isTyping } from "./dom";
import { fitBox, isUpperBody, motionBox, type Insets } from "./framing";
import { Mannequin } from "./mannequin";
import type { Motion } from "./motionJson";
import type { Playing } from "./playing";
import { Player, samplePose } from "./player";
import { formatTime } from "./sampleList";
import { canonicalSkeleton } from "./skeleton";
import { Stage, type ViewName } from "./stage";

const IDLE_TITLE = "Waiting for speech · idle";

export interface LoadOptions {
  /** "gesture": frame what the upper body sweeps (library units). */
  readonly framing?: ViewName;
  /** The audio element that clocks the motion (a take); absent: the player's own clock. */
  readonly audio?: HTMLAudioElement;
  readonly autoplay?: boolean;
}

export class Viewer {
  readonly stage: Stage;
  readonly mannequin = new Mannequin(canonicalSkeleton);
  readonly player: Player;
  readonly transport: Transport;
  private avatar: Avatar | null = null;
  /** The loop shown while nothing is loaded (null until it arrived: rest pose). */
  private idle: Motion | null = null;
  private readonly idleRoot = new Float32Array(3);
  private idleQuats = new Float32Array(0);
  private readonly ui = {
    viewport: el<HTMLDivElement>("viewport"),
    nowPlaying: el<HTMLDivElement>("now-playing"),
    card: el<HTMLElement>("unit-card"),
    controls: el<HTMLDivElement>("controls"),
    play: el<HTMLButtonElement>("play"),
    seek: el<HTMLInputElement>("seek"),
    time: el<HTMLOutputElement>("time"),
    speed: el<HTMLSelectElement>("speed"),
    loop: el<HTMLInputElement>("loop"),
    follow: el<HTMLInputElement>("follow"),
  };
  private readonly rootPos = new THREE.Vector3();
  private framing: ViewName = "body";
  /** The framing of whole-body motion (kiosk mode has its own). */
  defaultFraming: ViewName = "body";
  private box: THREE.Box3 | null = null;
  private _playing: Playing | null = null;
  private title = "Rest pose";
  private seeking = false;
  private shownTime = -1;
  private shownPlaying: boolean | null = null;
  /** Frames rendered so far, and when the current motion's first frame was drawn (performance.now()). */
  renderCount = 0;
  firstFrameAt: number | null = null;
  private firstFramePending = false;
  /** Called after each rendered frame with the time shown. */
  onFrame: ((time: number, playing: boolean) => void) | null = null;
  /** Called when the user presses play/pause, seeks or steps (kiosk idle timer). */
  onUserInput: (() => void) | null = null;
  /** While set, the loop draws nothing (the canvas keeps its last frame): see `waitForTake`. */
  private drawingHeld = false;

  constructor() {
    this.stage = new Stage(this.ui.viewport);
    this.stage.scene.add(this.mannequin.object);
    this.player = new Player({
      setPose: (root, quats) => {
        this.mannequin.setPose(root, quats);
        this.avatar?.setPose(root, quats);
      },
    });
    this.transport = new Transport(this.player);
    this.player.onChange = () => this.updateControls();
    this.stage.onResize = () => {
      if (!this.stage.userMoved) this.frameCurrent();
    };
    this.wireControls();
    this.updateControls();
    let last = performance.now();
    this.stage.renderer.setAnimationLoop((now: number) => {
      // Clamp the step so a hidden tab doesn't jump ahead on its return (the audio clock needs none).
      const dt = Math.min((now - last) / 1000, 0.1);
      last = now;
      this.transport.tick(dt);
      if (!this.player.current && this.idle) this.showIdle(now / 1000);
      const root = this.mannequin.rootWorldPosition(this.rootPos);
      if (this.ui.follow.checked) this.stage.follow(root);
      this.stage.groundAt(root);
      // The pose is always the clock's (the test hook and the camera read it); only the drawing waits.
      if (this.drawingHeld || !this.stage.gpuReady(now)) return;
      this.stage.render(now);
      this.renderCount++;
      if (this.firstFramePending) {
        this.firstFramePending = false;
        this.firstFrameAt = performance.now();
      }
      const s = this.player.state;
      this.onFrame?.(s.time, s.playing);
    });
  }

  /** What plays; null at rest. */
  get playing(): Playing | null {
    return this._playing;
  }

  /** Pose at any time of the current motion without showing it: root (3) and local quaternions (4 per joint). */
  sampleAt(time: number): { root: number[]; quats: number[] } | null {
    const m = this.player.current;
    if (!m) return null;
    const root = new Float32Array(3);
    const quats = new Float32Array(m.numJoints * 4);
    samplePose(m, time, root, quats);
    return { root: [...root], quats: [...quats] };
  }

  load(motion: Motion, playing: Playing, title: string, opts: LoadOptions = {}): void {
    this._playing = playing;
    this.framing = opts.framing ?? this.defaultFraming;
    this.box = this.framing === "gesture" ? motionBox(motion, this.mannequin, isUpperBody) : null;
    this.title = `${title} · ${motion.numFrames} frames @ ${motion.fps} fps`;
    this.transport.attach(opts.audio ?? null);
    this.transport.speed = Number(this.ui.speed.value);
    this.transport.loop = this.ui.loop.checked;
    const autoplay = opts.autoplay ?? true;
    this.player.load(motion, autoplay && !opts.audio);
    if (opts.audio) {
      this.transport.seek(0);
      if (autoplay) this.transport.play();
    }
    this.ui.seek.max = String(motion.duration);
    this.ui.seek.step = String(1 / motion.fps / 4);
    this.ui.seek.disabled = this.ui.play.disabled = false;
    this.ui.nowPlaying.textContent = this.title;
    this.firstFrameAt = null;
    this.firstFramePending = true;
    if (!this.stage.userMoved) this.frameCurrent();
  }

  /** Back to the idle loop (the rest pose without one) with nothing loaded (kiosk reset). */
  unload(): void {
    this.transport.attach(null);
    this._playing = null;
    this.player.unload();
    // Posed now, not at the next animation frame: until then the test hook (and the camera's framing) read the pose.
    if (this.idle) {
      this.showIdle(performance.now() / 1000);
    } else {
      this.mannequin.restPose();
      this.avatar?.setPose([0, 95, 0], canonicalSkeleton.joints.flatMap(() => [0, 0, 0, 1]));
    }
    this.title = this.idle ? IDLE_TITLE : "Rest pose";
    this.ui.nowPlaying.textContent = this.title;
    this.ui.seek.disabled = this.ui.play.disabled = true;
    this.framing = this.defaultFraming;
    this.box = null;
    this.frameCurrent();
    this.updateControls();
  }

  /**
   * While a take is being made and nothing of it has arrived (true), a software renderer draws
   * nothing: the canvas keeps its last frame. There is nothing new to show but the idle sway,
   * and each SwiftShader frame costs the CPU (50-70 ms of it measured here) that a server on
   * the same machine (a kiosk without a GPU) makes the take with. A GPU draws on.
   */
  waitForTake(waiting: boolean): void {
    this.drawingHeld = waiting && this.stage.quality === "low";
  }

  /** The loop to show while nothing is loaded. */
  setIdle(motion: Motion | null): void {
    this.idle = motion;
    this.idleQuats = new Float32Array(motion ? motion.numJoints * 4 : 0);
    if (!this.player.current) this.unload();
  }

  get idling(): boolean {
    return !this.player.current && this.idle !== null;
  }

  private showIdle(seconds: number): void {
    const m = this.idle as Motion;
    samplePose(m, seconds % m.duration, this.idleRoot, this.idleQuats);
    this.mannequin.setPose(this.idleRoot, this.idleQuats);
    this.avatar?.setPose(this.idleRoot, this.idleQuats);
  }

  /** The title line, e.g. while loading. */
  status(text: string | null): void {
    this.ui.nowPlaying.textContent = text ?? this.title;
  }

  /** Stand `avatar` in the mannequin's place; null: the capsule mannequin. */
  setAvatar(avatar: Avatar | null): void {
    if (this.avatar) this.stage.scene.remove(this.avatar.object);
    this.avatar = avatar;
    this.mannequin.object.visible = avatar === null;
    if (avatar) {
      this.stage.scene.add(avatar.object);
      // Pose it at once (paused or not).
      if (this.player.current) this.transport.seek(this.player.state.time);
      else {
        const pose = this.mannequin.currentPose();
        avatar.setPose(pose.root, pose.quats);
      }
    }
  }

  avatarJointWorldPosition(name: string): [number, number, number] | null {
    return this.avatar?.jointWorldPosition(name) ?? null;
  }

  get avatarJoints(): number {
    return this.avatar?.mappedJoints ?? 0;
  }

  // ---- camera framing ------------------------------------------------------------------

  /** Stage pixels under the overlays: title (or card) on top, controls below, card on the right. */
  private insets(): Insets {
    const v = this.ui.viewport.getBoundingClientRect();
    const bottom = Math.max(0, v.bottom - this.ui.controls.getBoundingClientRect().top);
    if (this.ui.card.hidden) return { top: Math.max(0, this.ui.nowPlaying.getBoundingClientRect().bottom - v.top), right: 0, bottom, left: 0 };
    const c = this.ui.card.getBoundingClientRect();
    // A side card (wide stage) takes a column; a full-width one (phone) takes the top.
    return c.width < v.width * 0.6 ? { top: 0, right: Math.max(0, v.right - c.left), bottom, left: 0 } : { top: Math.max(0, c.bottom - v.top), right: 0, bottom, left: 0 };
  }

  /** Put the camera where it shows what plays: the fitted gesture box, or a preset. */
  frameCurrent(): void {
    const root = this.mannequin.rootWorldPosition(this.rootPos);
    if (this.framing !== "gesture" || !this.box) return this.stage.frame(this.framing, root);
    const box = this.box.clone().translate(new THREE.Vector3(root.x, 0, root.z));
    const fit = fitBox(box, { fov: this.stage.camera.fov, ...this.stage.size, direction: this.stage.viewDirection("gesture"), insets: this.insets(), minDistance: 150 });
    this.stage.place(fit, root);
  }

  /** A close-up: the camera `distance` cm in front of (+Z) and a little above a joint of the character, looking at it. */
  lookAtJoint(name: string, distance: number): boolean {
    const p = this.avatar?.jointWorldPosition(name) ?? this.mannequin.jointWorldPosition(name);
    if (!p) return false;
    const target = new THREE.Vector3(...p);
    this.ui.follow.checked = false;
    this.stage.place({ target, position: target.clone().add(new THREE.Vector3(0.25 * distance, 0.2 * distance, distance)) }, this.mannequin.rootWorldPosition(this.rootPos));
    this.stage.userMoved = true;
    return true;
  }

  /** Re-frame after the room around the body changed (the card opened or closed). */
  reframe(): void {
    if (!this.stage.userMoved) this.frameCurrent();
  }

  // ---- controls ------------------------------------------------------------------------

  private updateControls(): void {
    const s = this.player.state;
    const ui = this.ui;
    const playing = this.transport.playing;
    if (playing !== this.shownPlaying) {
      this.shownPlaying = playing;
      ui.play.classList.toggle("playing", playing);
      ui.play.setAttribute("aria-label", playing ? "Pause" : "Play");
    }
    if (s.time !== this.shownTime) {
      this.shownTime = s.time;
      if (document.activeElement !== ui.seek || !this.seeking) ui.seek.value = String(s.time);
      ui.time.textContent = `${formatTime(Math.min(s.time, s.duration))} / ${formatTime(s.duration)}`;
      ui.time.title = `frame ${s.frame + 1} of ${s.numFrames}`;
    }
  }

  private wireControls(): void {
    const ui = this.ui;
    const input = () => this.onUserInput?.();
    ui.play.addEventListener("click", () => {
      input();
      this.transport.toggle();
    });
    ui.seek.addEventListener("pointerdown", () => (this.seeking = true));
    ui.seek.addEventListener("pointerup", () => (this.seeking = false));
    ui.seek.addEventListener("input", () => {
      input();
      this.transport.seek(Number(ui.seek.value));
    });
    ui.speed.addEventListener("change", () => (this.transport.speed = Number(ui.speed.value)));
    ui.loop.addEventListener("change", () => (this.transport.loop = ui.loop.checked));
    window.addEventListener("keydown", (ev) => {
      if (isTyping(ev.target) || ev.ctrlKey || ev.metaKey || ev.altKey) return;
      if (ev.key === " " || ev.code === "Space") {
        ev.preventDefault();
        input();
        this.transport.toggle();
      } else if (ev.key === "ArrowRight" || ev.key === "ArrowLeft") {
        ev.preventDefault();
        input();
        this.transport.step((ev.key === "ArrowRight" ? 1 : -1) * (ev.shiftKey ? 10 : 1));
      } else if (ev.key === "f" || ev.key === "F") {
        this.frameCurrent();
      }
    });
  }

  /** Disable the controls' own loop (kiosk: a take plays once). */
  setLoop(loop: boolean): void {
    this.ui.loop.checked = loop;
    this.transport.loop = loop;
  }
}
