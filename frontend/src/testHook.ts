/**
 * `window.__gesticulate`: a small read-only hook for end-to-end tests and debugging.
 *
 *   state()                  -> { time, frame, playing, sampleId, numFrames }
 *                               time in seconds, frame = index of the frame shown,
 *                               sampleId = the /api/samples id, "library:<unit id>" for a
 *                               gesture library unit, "bvh:<file name>" for an imported BVH,
 *                               "file:<name>" for a local motion JSON, or null before
 *                               anything is loaded.
 *   jointWorldPosition(name) -> [x, y, z] world position of a canonical joint in cm
 *                               (Y up, +Z forward), or null for an unknown joint;
 *                               "<joint>:end" is its end site, e.g. "RightHandIndex3:end"
 *                               (the index fingertip).
 */
export interface ViewerState {
  readonly time: number;
  readonly frame: number;
  readonly playing: boolean;
  readonly sampleId: string | null;
  readonly numFrames: number;
}

export interface GesticulateHook {
  state(): ViewerState;
  jointWorldPosition(name: string): [number, number, number] | null;
}

declare global {
  interface Window {
    __gesticulate?: GesticulateHook;
  }
}

export function installTestHook(hook: GesticulateHook): void {
  window.__gesticulate = hook;
}
