/**
 * What the character does while nobody speaks, never a T-pose: a real capture (the BEAT2
 * speaker's take, served as a sample), or, on a server without the data folder, the generator's
 * own calm motion with no speech (/api/idle, pipeline/idle.py). Either keeps only its slow
 * drift, as the pipeline does where nobody speaks (pipeline/pauses.py keeps a 1 s moving average
 * applied twice; here 2 s, since the speaker never rests), so the gestures go and the sway,
 * breathing and weight shifts stay.
 * Its calmest stretch (least wrist and hip travel) is cut out and made into a seamless loop:
 * the loop's first frames are faded in from the frames that follow its end in the capture,
 * so the wrap from the last frame to the first is a step the actor really made. Last, every
 * pose is drawn halfway to the loop's mean pose: even slowed, this speaker's hands wander
 * ~30 cm in 3 s, more than someone waiting does.
 */
import { slerpFlat } from "./player";
import type { Motion } from "./motionJson";
import type { SkeletonDef } from "./skeleton";

/** The sample the idle loop is cut from when the server has no idle motion, and how long the loop is. */
export const IDLE_SAMPLE = "beat2-2_scott_0_1_1";
export const IDLE_SECONDS = 8;
export const IDLE_FADE_SECONDS = 1.5;
/** Width of the moving average that keeps the slow drift. */
export const IDLE_SLOW_SECONDS = 2;
/** How much of the drift around the mean pose stays. */
export const IDLE_KEEP = 0.5;

/** A centred moving average of `width` frames (shorter at the ends), per channel of `stride` numbers. */
function movingAverage(data: Float32Array, frames: number, stride: number, width: number): Float32Array {
  const out = new Float32Array(data.length);
  const half = Math.floor(width / 2);
  const sum = new Float64Array(stride);
  let lo = 0, hi = 0; // window [lo, hi)
  for (let f = 0; f < frames; f++) {
    const [a, b] = [Math.max(0, f - half), Math.min(frames, f - half + width)];
    for (; hi < b; hi++) for (let c = 0; c < stride; c++) sum[c] = (sum[c] as number) + (data[hi * stride + c] as number);
    for (; lo < a; lo++) for (let c = 0; c < stride; c++) sum[c] = (sum[c] as number) - (data[lo * stride + c] as number);
    for (let c = 0; c < stride; c++) out[f * stride + c] = (sum[c] as number) / (hi - lo);
  }
  return out;
}

/**
 * The motion's slow drift: root and joint rotations through a `seconds`-wide moving average,
 * twice. Quaternions are first put on one hemisphere along time, and renormalised after.
 */
export function slowDrift(m: Motion, seconds: number = IDLE_SLOW_SECONDS): Motion {
  const J = m.numJoints;
  const width = Math.max(1, Math.round(seconds * m.fps));
  const q = Float32Array.from(m.rotations);
  for (let f = 1; f < m.numFrames; f++) {
    for (let j = 0; j < J; j++) {
      const [o, p] = [(f * J + j) * 4, ((f - 1) * J + j) * 4];
      let dot = 0;
      for (let c = 0; c < 4; c++) dot += (q[o + c] as number) * (q[p + c] as number);
      if (dot < 0) for (let c = 0; c < 4; c++) q[o + c] = -(q[o + c] as number);
    }
  }
  const rot = movingAverage(movingAverage(q, m.numFrames, J * 4, width), m.numFrames, J * 4, width);
  for (let k = 0; k < rot.length; k += 4) {
    const n = Math.hypot(rot[k] as number, rot[k + 1] as number, rot[k + 2] as number, rot[k + 3] as number) || 1;
    for (let c = 0; c < 4; c++) rot[k + c] = (rot[k + c] as number) / n;
  }
  const root = movingAverage(movingAverage(m.root, m.numFrames, 3, width), m.numFrames, 3, width);
  return { ...m, root, rotations: rot };
}

/** World joint positions of every frame (cm): numFrames * numJoints * 3, by forward kinematics. */
export function framePositions(m: Motion, sk: SkeletonDef): Float32Array {
  const J = m.numJoints;
  const out = new Float32Array(m.numFrames * J * 3);
  const wq = new Float64Array(J * 4);
  for (let f = 0; f < m.numFrames; f++) {
    for (let j = 0; j < J; j++) {
      const q = (f * J + j) * 4;
      const [x, y, z, w] = [m.rotations[q], m.rotations[q + 1], m.rotations[q + 2], m.rotations[q + 3]] as number[];
      const p = sk.joints[j]?.parent ?? -1;
      const o = (f * J + j) * 3;
      if (p < 0) {
        wq.set([x as number, y as number, z as number, w as number], j * 4);
        out.set([m.root[f * 3] as number, m.root[f * 3 + 1] as number, m.root[f * 3 + 2] as number], o);
        continue;
      }
      const [px, py, pz, pw] = [wq[p * 4], wq[p * 4 + 1], wq[p * 4 + 2], wq[p * 4 + 3]] as number[];
      // Offset turned by the parent's world rotation (q v q*), added to the parent's position.
      const [ox, oy, oz] = sk.joints[j]?.offset ?? [0, 0, 0];
      const tx = 2 * ((py as number) * oz - (pz as number) * oy), ty = 2 * ((pz as number) * ox - (px as number) * oz), tz = 2 * ((px as number) * oy - (py as number) * ox);
      const po = (f * J + p) * 3;
      out[o] = (out[po] as number) + ox + (pw as number) * tx + ((py as number) * tz - (pz as number) * ty);
      out[o + 1] = (out[po + 1] as number) + oy + (pw as number) * ty + ((pz as number) * tx - (px as number) * tz);
      out[o + 2] = (out[po + 2] as number) + oz + (pw as number) * tz + ((px as number) * ty - (py as number) * tx);
      // World rotation = parent world * local.
      wq[j * 4] = (pw as number) * (x as number) + (px as number) * (w as number) + (py as number) * (z as number) - (pz as number) * (y as number);
      wq[j * 4 + 1] = (pw as number) * (y as number) - (px as number) * (z as number) + (py as number) * (w as number) + (pz as number) * (x as number);
      wq[j * 4 + 2] = (pw as number) * (z as number) + (px as number) * (y as number) - (py as number) * (x as number) + (pz as number) * (w as number);
      wq[j * 4 + 3] = (pw as number) * (w as number) - (px as number) * (x as number) - (py as number) * (y as number) - (pz as number) * (z as number);
    }
  }
  return out;
}

/** Per frame, how fast the wrists and hips move (cm per frame, summed). */
export function activity(m: Motion, sk: SkeletonDef): Float64Array {
  const pos = framePositions(m, sk);
  const J = m.numJoints;
  const watched = ["LeftHand", "RightHand", "Hips"].map((n) => sk.index.get(n)).filter((j): j is number => j !== undefined);
  const out = new Float64Array(m.numFrames);
  for (let f = 1; f < m.numFrames; f++) {
    let s = 0;
    for (const j of watched) {
      const a = ((f - 1) * J + j) * 3, b = (f * J + j) * 3;
      s += Math.hypot((pos[b] as number) - (pos[a] as number), (pos[b + 1] as number) - (pos[a + 1] as number), (pos[b + 2] as number) - (pos[a + 2] as number));
    }
    out[f] = s;
  }
  return out;
}

/** First frame of the `length`-frame window with the least summed activity (a `tail` of frames after it must exist too). */
export function calmestWindow(act: ArrayLike<number>, length: number, tail: number): number {
  const n = act.length;
  if (n < length + tail) return 0;
  let sum = 0;
  for (let f = 0; f < length; f++) sum += act[f] as number;
  let best = sum, at = 0;
  for (let s = 1; s + length + tail <= n; s++) {
    sum += (act[s + length - 1] as number) - (act[s - 1] as number);
    if (sum < best) [best, at] = [sum, s];
  }
  return at;
}

/**
 * Frames [start, start + length) as a loop: frame k < fade is the capture's frame
 * start + length + k faded (smoothstep) into frame start + k, so frame length - 1 is followed
 * by what followed it in the capture. A copy of frame 0 closes it (length + 1 frames), so
 * time modulo its duration plays it round without a double frame. The root keeps its height;
 * its drift over the floor is taken out (the loop stands where the body stands).
 */
export function seamlessLoop(m: Motion, start: number, length: number, fade: number): Motion {
  if (start < 0 || fade < 1 || start + length + fade > m.numFrames) throw new Error(`the capture is too short for a ${length}-frame loop`);
  const J = m.numJoints;
  const rotations = new Float32Array((length + 1) * J * 4);
  const root = new Float32Array((length + 1) * 3);
  for (let k = 0; k < length; k++) {
    const a = start + k;
    const w = k < fade ? 1 - ((k / fade) ** 2 * (3 - 2 * (k / fade))) : 0; // weight of the frame after the end
    const b = start + length + Math.min(k, fade - 1);
    for (let j = 0; j < J; j++) slerpFlat(rotations, (k * J + j) * 4, m.rotations, (a * J + j) * 4, m.rotations, (b * J + j) * 4, w);
    for (let c = 0; c < 3; c++) root[k * 3 + c] = (m.root[a * 3 + c] as number) * (1 - w) + (m.root[b * 3 + c] as number) * w;
  }
  let cx = 0, cz = 0;
  for (let k = 0; k < length; k++) [cx, cz] = [cx + (root[k * 3] as number) / length, cz + (root[k * 3 + 2] as number) / length];
  for (let k = 0; k < length; k++) [root[k * 3], root[k * 3 + 2]] = [(root[k * 3] as number) - cx, (root[k * 3 + 2] as number) - cz];
  rotations.copyWithin(length * J * 4, 0, J * 4);
  root.copyWithin(length * 3, 0, 3);
  return { ...m, numFrames: length + 1, duration: length / m.fps, root, rotations, words: [], segments: [], gamma: null, meta: { ...m.meta, idleFrom: start } };
}

/** Every frame drawn towards the motion's mean pose, keeping `keep` of its difference (slerp; the root lerped). */
export function towardsMean(m: Motion, keep: number): Motion {
  const J = m.numJoints;
  const mean = new Float32Array(J * 4);
  for (let j = 0; j < J; j++) {
    const s = [0, 0, 0, 0];
    for (let f = 0; f < m.numFrames; f++) {
      const o = (f * J + j) * 4;
      const sign = f > 0 && (m.rotations[o] as number) * (m.rotations[j * 4] as number) + (m.rotations[o + 1] as number) * (m.rotations[j * 4 + 1] as number) + (m.rotations[o + 2] as number) * (m.rotations[j * 4 + 2] as number) + (m.rotations[o + 3] as number) * (m.rotations[j * 4 + 3] as number) < 0 ? -1 : 1;
      for (let c = 0; c < 4; c++) s[c] = (s[c] as number) + sign * (m.rotations[o + c] as number);
    }
    const n = Math.hypot(...s) || 1;
    for (let c = 0; c < 4; c++) mean[j * 4 + c] = (s[c] as number) / n;
  }
  const rootMean = [0, 1, 2].map((c) => {
    let s = 0;
    for (let f = 0; f < m.numFrames; f++) s += m.root[f * 3 + c] as number;
    return s / m.numFrames;
  });
  const rotations = new Float32Array(m.rotations.length);
  const root = new Float32Array(m.root.length);
  for (let f = 0; f < m.numFrames; f++) {
    for (let j = 0; j < J; j++) slerpFlat(rotations, (f * J + j) * 4, mean, j * 4, m.rotations, (f * J + j) * 4, keep);
    for (let c = 0; c < 3; c++) root[f * 3 + c] = (rootMean[c] as number) + keep * ((m.root[f * 3 + c] as number) - (rootMean[c] as number));
  }
  return { ...m, root, rotations };
}

/** The idle loop cut from a capture: the slow drift of its calmest `seconds`, made seamless, calmed. */
export function idleLoop(capture: Motion, sk: SkeletonDef, seconds = IDLE_SECONDS, fadeSeconds = IDLE_FADE_SECONDS): Motion {
  const m = slowDrift(capture);
  const length = Math.min(Math.round(seconds * m.fps), m.numFrames - 2);
  const fade = Math.max(1, Math.min(Math.round(fadeSeconds * m.fps), m.numFrames - length));
  return towardsMean(seamlessLoop(m, calmestWindow(activity(m, sk), length, fade), length, fade), IDLE_KEEP);
}
