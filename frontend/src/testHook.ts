/**
 * `window.__gesticulate`: a small read-only hook for end-to-end tests and debugging.
 *
 *   state()                  -> ViewerState (below)
 *   jointWorldPosition(name) -> [x, y, z] world position of a canonical joint in cm
 *                               (Y up, +Z forward), or null for an unknown joint;
 *                               "<joint>:end" is its end site, e.g. "RightHandIndex3:end"
 *                               (the index fingertip).
 *   samplePose(t)            -> the current motion's pose at time t without showing it:
 *                               { root: [x, y, z], quats: [x, y, z, w, ...] } (skeleton order), or null.
 *   avatarJointWorldPosition(name) -> like jointWorldPosition, for the character's bone
 *                               of that canonical joint (null for the capsules or without that bone).
 *   lookAt(name, distance)   -> the one call that changes the page: a camera close-up of a joint
 *                               (for pictures of the hands); false for an unknown joint.
 *   live()                   -> the live session's figures (livePanel.ts `LiveReport`): its state,
 *                               the loudness of what was sent with each 10 ms's capture time, and
 *                               when each session frame was first on screen; null before one.
 */
import type { LiveReport } from "./liveReport";

export interface ViewerState {
  /** Animation time: the time of the pose on screen, seconds. */
  readonly time: number;
  /** Index of the frame shown (frame i is at i / fps). */
  readonly frame: number;
  readonly playing: boolean;
  /**
   * What plays: the /api/samples id, "library:<unit id>", "bvh:<file name>", "file:<name>",
   * "take:<take id>", or null before anything is loaded.
   */
  readonly sampleId: string | null;
  readonly numFrames: number;
  /** The take on the stage, or null. */
  readonly takeId: string | null;
  /** `audio.currentTime` of the take's audio element, read now; null when no audio clocks the motion. */
  readonly audioTime: number | null;
  readonly audioPaused: boolean | null;
  /** Frames rendered since the page loaded (for frame-rate measurements). */
  readonly renderCount: number;
  /** performance.now() when the current motion's first frame was drawn, null before. */
  readonly firstFrameAt: number | null;
  /** Kiosk mode's phase, or null outside kiosk mode. */
  readonly kiosk: string | null;
  /** The stage's pixel ratio now (lowered on software WebGL to keep the frame rate). */
  readonly pixelRatio: number;
  /** Number of joints the avatar plays, 0 without one (the capsule mannequin). */
  readonly avatarJoints: number;
  /** The character on the stage: a bundled id ("mannequin-f"), "capsules", or "own:<file name>". */
  readonly character: string;
  /** True while nothing is loaded and the idle loop plays. */
  readonly idle: boolean;
  /** The live session's state ("connecting", "live", "stopping", "saved", "ended", "failed"), null before one. */
  readonly live: string | null;
}

export interface GesticulateHook {
  state(): ViewerState;
  jointWorldPosition(name: string): [number, number, number] | null;
  samplePose(time: number): { root: number[]; quats: number[] } | null;
  avatarJointWorldPosition(name: string): [number, number, number] | null;
  lookAt(name: string, distance: number): boolean;
  live(): LiveReport | null;
}

declare global {
  interface Window {
    __gesticulate?: GesticulateHook;
  }
}

export function installTestHook(hook: GesticulateHook): void {
  window.__gesticulate = hook;
}
