/** Before the e2e run: the speech WAV that uploads and the fake microphone use (espeak-ng, not committed). */
import { execFileSync } from "node:child_process";
import { existsSync, mkdirSync } from "node:fs";
import { dirname } from "node:path";
import { SPEECH_TEXT, speechWav } from "./paths";

export default function globalSetup(): void {
  mkdirSync(dirname(speechWav), { recursive: true });
  // Always written afresh: the text may change, and the fake microphone reads this file.
  execFileSync("espeak-ng", ["-s", "150", "-w", speechWav, SPEECH_TEXT]);
  if (!existsSync(speechWav)) throw new Error(`espeak-ng wrote no ${speechWav}`);
}
