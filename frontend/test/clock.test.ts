import { describe, expect, it } from "vitest";
import { stepTime, Transport, type MediaClock } from "../src/clock";
import { parseMotion } from "../src/motionJson";
import { Player } from "../src/player";
import { canonicalSkeleton as sk } from "../src/skeleton";
import { axisAngle, motionDoc } from "./helpers";

/** A media element's clock in memory: time moves only when `advance` says (as decoding audio would). */
class ManualMedia implements MediaClock {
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
  /** Like a media element, land seeks on a sample grid (null: exactly). */
  grid: number | null = null;
  private t = 0;
  get currentTime(): number {
    return this.t;
  }
  set currentTime(v: number) {
    this.t = this.grid ? Math.floor(v / this.grid) * this.grid : v;
  }
  advance(dt: number): void {
    if (!this.paused) this.t = Math.min(this.duration, this.t + dt * this.playbackRate);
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

  it("shows the stepped frame although the audio lands a sample before it", () => {
    const { player, transport, media } = setup();
    media.grid = 1 / 16000;
    transport.seek(1.0);
    for (let k = 1; k <= 25; k++) {
      transport.step(1);
      transport.tick(0.016); // frames drawn while paused keep it
      expect(player.state.frame).toBe(30 + k);
      expect(Math.abs(media.currentTime - (30 + k) / 30)).toBeLessThan(1 / 16000);
    }
    transport.step(-3);
    expect(player.state.frame).toBe(52);
    // Playing or seeking lets the audio clock rule again.
    transport.play();
    media.advance(0.1);
    transport.tick(0.1);
    expect(player.state.time).toBe(media.currentTime);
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
