import { describe, expect, it } from "vitest";
import { stepTime, Transport, type MediaClock } from "../src/clock";
import { parseMotion } from "../src/motionJson";
import { Player } from "../src/player";
import { canonicalSkeleton as sk } from "../src/skeleton";
import { axisAngle, motionDoc } from "./helpers";

/** A media element's clock in memory: time moves only when `advance` says (as decoding audio would). */
class ManualMedia implements MediaClock {
  currentTime = 0;
  playbackRate = 1;
  loop = false;
  paused = true;
  duration = 2;
  refuse = false;
  async play(): Promise<void> {
    if (this.refuse) throw new Error("NotAllowedError");
    this.paused = false;
  }
  pause(): void {
    this.paused = true;
  }
  advance(dt: number): void {
    if (!this.paused) this.currentTime = Math.min(this.duration, this.currentTime + dt * this.playbackRate);
  }
}

const motion = parseMotion(motionDoc(61, (t, j) => (j === "RightArm" ? axisAngle([0, 0, 1], t / 60) : [0, 0, 0, 1])), sk);

function setup() {
  const poses: number[] = [];
  const player = new Player({ setPose: (_root, q) => poses.push(q[(sk.index.get("RightArm") as number) * 4 + 2] as number) });
  const transport = new Transport(player);
  player.load(motion, false);
  const media = new ManualMedia();
  transport.attach(media);
  return { player, transport, media, poses };
}

describe("audio clock", () => {
  it("shows the pose at audio.currentTime on every frame, whatever the wall-clock step", () => {
    const { player, transport, media } = setup();
    transport.play();
    for (const [audioStep, wallStep] of [[0.016, 0.05], [0.1, 0.001], [0.033, 0.033], [0.5, 0.1]] as const) {
      media.advance(audioStep);
      transport.tick(wallStep);
      expect(player.state.time).toBe(media.currentTime);
    }
    expect(player.state.playing).toBe(true);
  });

  it("seek, pause and step move the audio, and the pose follows at once", () => {
    const { player, transport, media } = setup();
    transport.seek(1.2);
    expect(media.currentTime).toBe(1.2);
    expect(player.state.time).toBe(1.2);
    expect(player.state.frame).toBe(36);
    transport.play();
    transport.step(3);
    expect(media.paused).toBe(true);
    expect(player.state.frame).toBe(39);
    expect(media.currentTime).toBeCloseTo(39 / 30, 12);
    transport.step(-100);
    expect(media.currentTime).toBe(0);
    transport.toggle();
    expect(transport.playing).toBe(true);
    transport.toggle();
    expect(transport.playing).toBe(false);
  });

  it("passes speed and loop to the audio, and reports a refused play()", async () => {
    const { transport, media } = setup();
    transport.speed = 0.5;
    transport.loop = true;
    expect(media.playbackRate).toBe(0.5);
    expect(media.loop).toBe(true);
    media.refuse = true;
    let refused = false;
    transport.onPlayError = () => (refused = true);
    transport.play();
    await Promise.resolve();
    await Promise.resolve();
    expect(refused).toBe(true);
  });

  it("falls back to the player's own clock without audio", () => {
    const { player, transport, media } = setup();
    transport.attach(null);
    expect(transport.audio).toBeNull();
    player.play();
    transport.tick(0.5);
    expect(player.state.time).toBeCloseTo(0.5, 12);
    expect(media.currentTime).toBe(0);
  });

  it("steps by whole frames from the frame shown", () => {
    expect(stepTime(1.0, 1, 30, 2)).toBeCloseTo(31 / 30, 12);
    expect(stepTime(1.01, 1, 30, 2)).toBeCloseTo(31 / 30, 12);
    expect(stepTime(0.1, -1, 30, 2)).toBeCloseTo(2 / 30, 12); // 0.1 * 30 is 3.0000000000000004
    expect(stepTime(1.99, 10, 30, 2)).toBe(2);
  });
});
