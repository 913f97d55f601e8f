import { describe, expect, it } from "vitest";
import { canonicalSkeleton } from "../src/skeleton";
import { CaptureClock } from "../src/liveSchedule";
import { LivePlayer } from "../src/livePlayer";
import { samplePose } from "../src/player";

const joints = canonicalSkeleton.joints.map((j) => j.name);
/** Frames `start..start+n`: frame f has root x = f. */
const frames = (start: number, n: number) =>
  Array.from({ length: n }, (_, i) => ({ root: [start + i, 95, 0], q: joints.map(() => [0, 0, 0, 1]) }));

/** A player 1 s behind the voice, sample 0 captured at page time 0, "now" settable. */
function setup(delaySeconds = 1) {
  let now = 0;
  const clock = new CaptureClock(16000);
  clock.add(640, 40); // the first block: sample 0 at 0 ms
  const player = new LivePlayer({ fps: 30, joints, delaySeconds }, clock, () => now);
  return { player, setNow: (ms: number) => (now = ms) };
}

/** The root x the viewer's player would show at the live clock's time now. */
function shownRootX(player: LivePlayer): number {
  const root = new Float32Array(3);
  samplePose(player.motion, player.currentTime, root, new Float32Array(player.motion.numJoints * 4));
  return root[0] as number;
}

describe("LivePlayer", () => {
  it("shows frame k `delay` seconds after its audio was captured, blended between frames", () => {
    const { player, setNow } = setup();
    setNow(900);
    player.add(0, frames(0, 30));
    expect(player.pick()).toBeNull(); // nothing is due before 1 s
    expect(player.stats.messageSlackMs[0]).toBeCloseTo(100, 6); // frame 0 is due 100 ms later
    setNow(1000 + 10.5 * (1000 / 30));
    expect(shownRootX(player)).toBeCloseTo(10.5, 4);
    player.rendered();
    expect(player.stats.shown).toBe(10);
    expect(player.stats.firstShownAt).toHaveLength(11);
  });

  it("skips frames that come after their slot, and holds the newest frame meanwhile", () => {
    const { player, setNow } = setup();
    player.add(0, frames(0, 10));
    setNow(1000 + 20.5 * (1000 / 30)); // frame 20 due; 10.. have not come
    expect(shownRootX(player)).toBeCloseTo(9, 4); // held
    expect(player.pick()?.held).toBe(true);
    player.add(10, frames(10, 15)); // 10..19 are late, 20.. are not
    expect(player.stats.late).toBe(10);
    expect(player.stats.received).toBe(25);
    expect(shownRootX(player)).toBeCloseTo(20.5, 4);
  });

  it("plays across the ring's end without a jump, in flat memory", () => {
    const { player, setNow } = setup();
    const cap = player.motion.capacity;
    const bytes = player.motion.rotations.byteLength;
    for (let k = 0; k <= 2 * cap; k += 30) {
      setNow(1000 + (k - 30) * (1000 / 30)); // each second of frames comes a second before it is due
      player.add(k, frames(k, 30));
    }
    const k = 2 * cap - 1; // the ring's last slot, blending into slot 0
    setNow(1000 + (k + 0.5) * (1000 / 30));
    expect(shownRootX(player)).toBeCloseTo(k + 0.5, 3);
    expect(player.motion.rotations.byteLength).toBe(bytes);
  });

  it("never moves backwards, and drops frames further ahead than it holds", () => {
    const { player, setNow } = setup();
    setNow(2000);
    const due = player.due();
    setNow(1990);
    expect(player.due()).toBe(due);
    player.add(30 + player.motion.capacity + 5, frames(0, 1));
    expect(player.stats.early).toBe(1);
  });
});
