/**
 * Kiosk mode (`?kiosk=1`): full screen, one big button (tap to talk, tap to stop), and the
 * screen resets after a while without anyone touching it. Live by default: the character
 * moves with the visitor while they speak (livePanel.ts); `?mode=record` is the one-button
 * record flow instead (speak, wait, then the take plays by itself).
 */

export interface KioskOptions {
  readonly enabled: boolean;
  /** Seconds without input after a take ends before the kiosk resets (`?idle=`). */
  readonly idleSeconds: number;
  /** The longest recording (`?max=`), seconds. */
  readonly maxRecordSeconds: number;
  /** Style prompt for every take (`?style=`). */
  readonly style: string;
  /** Live mode (the default); false with `?mode=record`. */
  readonly live: boolean;
}

function positive(v: string | null, fallback: number): number {
  const n = v === null ? Number.NaN : Number(v);
  return Number.isFinite(n) && n > 0 ? n : fallback;
}

export function kioskOptions(search: string): KioskOptions {
  const p = new URLSearchParams(search);
  const flag = p.get("kiosk");
  return {
    enabled: flag !== null && flag !== "0" && flag !== "false",
    idleSeconds: positive(p.get("idle"), 45),
    maxRecordSeconds: positive(p.get("max"), 20),
    style: (p.get("style") ?? "").slice(0, 200),
    live: p.get("mode") !== "record",
  };
}

export type KioskPhase = "ready" | "recording" | "working" | "playing" | "finished" | "connecting" | "live" | "stopping";

/** The big button's text for each phase. */
export const KIOSK_LABELS: Readonly<Record<KioskPhase, { title: string; hint: string }>> = {
  ready: { title: "Tap and speak", hint: "Say a sentence or two, then tap again" },
  recording: { title: "Tap when done", hint: "Listening…" },
  working: { title: "One moment", hint: "Making the gestures…" },
  playing: { title: "Playing", hint: "Tap to start over" },
  finished: { title: "Tap and speak", hint: "Try another sentence" },
  connecting: { title: "One moment", hint: "Connecting…" },
  live: { title: "Tap when done", hint: "Speak: I move with you" },
  stopping: { title: "One moment", hint: "Saving…" },
};

/**
 * The idle timer: `poke()` on every input; `due()` once `idleSeconds` passed since the last
 * poke while armed. Time comes from `now` (ms) so it can be tested without waiting.
 */
export class IdleTimer {
  private last: number;
  private armed = false;

  constructor(
    private readonly idleMs: number,
    private readonly now: () => number = () => performance.now(),
  ) {
    this.last = now();
  }

  poke(): void {
    this.last = this.now();
  }

  /** Start counting (from now); `disarm` stops it. */
  arm(): void {
    this.armed = true;
    this.poke();
  }

  disarm(): void {
    this.armed = false;
  }

  due(): boolean {
    return this.armed && this.now() - this.last >= this.idleMs;
  }

  /** Seconds until `due()`, for the countdown; Infinity while disarmed. */
  remaining(): number {
    return this.armed ? Math.max(0, (this.idleMs - (this.now() - this.last)) / 1000) : Infinity;
  }
}
