import { describe, expect, it } from "vitest";
import { kioskOptions } from "../src/kiosk";
import { endText, liveStatusText, micErrorText, parseServerMessage, startMessage, STOP_MESSAGE, type LiveEnd } from "../src/liveProtocol";

const end = (over: Partial<LiveEnd>): LiveEnd => ({ code: 1000, message: "", retryAfter: null, saved: false, maxSeconds: null, started: true, ...over });

describe("messages", () => {
  it("starts with 16 kHz s16le, the style, seed and save", () => {
    expect(JSON.parse(startMessage({ style: "happy", seed: 3, save: true }))).toEqual({ type: "start", sampleRate: 16000, format: "s16le", style: "happy", seed: 3, save: true });
    expect(JSON.parse(STOP_MESSAGE)).toEqual({ type: "stop" });
  });

  it("reads what the server sends and nothing else", () => {
    expect(parseServerMessage(JSON.stringify({ type: "ready", session: "s1", fps: 30, joints: ["Hips"], delaySeconds: 1.2, maxSeconds: 300 }))).toEqual({
      type: "ready", session: "s1", fps: 30, joints: ["Hips"], delaySeconds: 1.2, maxSeconds: 300,
    });
    expect(parseServerMessage(JSON.stringify({ type: "ready", session: "s1", fps: 30, joints: ["Hips"], delaySeconds: 1 }))).toMatchObject({ maxSeconds: null });
    expect(parseServerMessage(JSON.stringify({ type: "ready", session: "s1", fps: 0, joints: ["Hips"], delaySeconds: 1 }))).toBeNull();
    expect(parseServerMessage(JSON.stringify({ type: "ready", session: "s1", fps: 30, joints: [], delaySeconds: 1 }))).toBeNull();
    expect(parseServerMessage(JSON.stringify({ type: "frames", start: 4, frames: [{}, {}] }))).toEqual({ type: "frames", start: 4, frames: [{}, {}] });
    expect(parseServerMessage(JSON.stringify({ type: "frames", start: -1, frames: [] }))).toBeNull();
    expect(parseServerMessage(JSON.stringify({ type: "words", words: [{ word: "hi", start: 0.1, end: 0.3 }] }))).toEqual({ type: "words", words: [{ word: "hi", start: 0.1, end: 0.3 }] });
    expect(parseServerMessage(JSON.stringify({ type: "words", words: [{ word: "hi" }] }))).toBeNull();
    expect(parseServerMessage(JSON.stringify({ type: "take", id: "t_abc123" }))).toEqual({ type: "take", id: "t_abc123" });
    expect(parseServerMessage(JSON.stringify({ type: "error", message: "busy", retryAfter: 12 }))).toEqual({ type: "error", message: "busy", retryAfter: 12 });
    expect(parseServerMessage(JSON.stringify({ type: "error" }))).toEqual({ type: "error", message: "", retryAfter: null });
    expect(parseServerMessage("not json")).toBeNull();
    expect(parseServerMessage("[1]")).toBeNull();
    expect(parseServerMessage(JSON.stringify({ type: "mystery" }))).toBeNull();
  });
});

describe("endText", () => {
  it("says saved, or not, for a normal close", () => {
    expect(endText(end({ saved: true }))).toEqual({ text: "Saved: the take is in the history.", kind: "done" });
    expect(endText(end({})).kind).toBe("done");
  });

  it("turns busy into a retry hint in whole seconds", () => {
    const t = endText(end({ code: 1013, message: "too many live sessions", retryAfter: 4.2 }));
    expect(t.kind).toBe("error");
    expect(t.text).toContain("busy");
    expect(t.text).toContain("Try again in 5 s.");
    expect(endText(end({ code: 1013 })).text).toContain("Try again in a moment.");
  });

  it("names the time limit and whether the take was kept", () => {
    expect(endText(end({ code: 4408, saved: true, maxSeconds: 120 }))).toEqual({ text: "Time limit reached (120 s): the take is saved in the history.", kind: "done" });
    expect(endText(end({ code: 4408 })).kind).toBe("error");
  });

  it("passes the server's reason on for the policy, format, size and malformed closes", () => {
    expect(endText(end({ code: 1008, message: "audio arrives faster than real time" })).text).toBe("The server refused the live session: audio arrives faster than real time.");
    expect(endText(end({ code: 1008 })).text).toContain("not allowed");
    expect(endText(end({ code: 1003, message: "sampleRate must be 16000" })).text).toBe("The server refused the audio format: sampleRate must be 16000.");
    expect(endText(end({ code: 1009 })).text).toBe("An audio message was too big for the server.");
    expect(endText(end({ code: 4400, message: "unknown message type." })).text).toBe("The server did not understand a message from the page: unknown message type.");
    for (const code of [1003, 1008, 1009, 4400, 1011, 1001, 4999]) expect(endText(end({ code })).kind).toBe("error");
  });

  it("tells a lost connection from a server without live mode", () => {
    expect(endText(end({ code: 1006, started: true })).text).toContain("lost");
    expect(endText(end({ code: 1006, started: false })).text).toContain("Could not reach live mode");
  });
});

describe("micErrorText", () => {
  it("says what to do for each microphone failure", () => {
    expect(micErrorText({ name: "NotAllowedError" })).toContain("refused");
    expect(micErrorText({ name: "NotFoundError" })).toContain("No microphone");
    expect(micErrorText({ name: "NotReadableError" })).toContain("could not be opened");
    expect(micErrorText(new Error("boom"))).toContain("boom");
  });
});

describe("liveStatusText", () => {
  it("says what the person can do in each state", () => {
    expect(liveStatusText("connecting", { seconds: 0, delay: null, max: null })).toContain("allow the microphone");
    expect(liveStatusText("live", { seconds: 12.3, delay: 1.2, max: 300 })).toBe("Live: speak · the character moves 1.2 s behind you · 0:12.3 of 5:00.0");
    expect(liveStatusText("stopping", { seconds: 0, delay: null, max: null })).toContain("saving");
  });
});

describe("kiosk options", () => {
  it("is live by default, the record flow with ?mode=record", () => {
    expect(kioskOptions("?kiosk=1").live).toBe(true);
    expect(kioskOptions("?kiosk=1&mode=record").live).toBe(false);
  });
});
