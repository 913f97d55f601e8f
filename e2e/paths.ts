/** Paths and settings shared by the Playwright config, its global setup and the specs. */
import { mkdtempSync } from "node:fs";
import { tmpdir } from "node:os";
import { dirname, join, resolve } from "node:path";
import { fileURLToPath } from "node:url";

export const repoRoot = resolve(dirname(fileURLToPath(import.meta.url)), "..");
export const imagesDir = resolve(repoRoot, "docs/images");
/** Generated at test time (global-setup.ts), under the ignored build/ folder. */
export const speechWav = resolve(repoRoot, "build/e2e/speech.wav");
export const SPEECH_TEXT = "Hello and welcome. Today I will show you three simple ideas. One, two, and three. Thank you.";

export const port = Number(process.env.E2E_PORT ?? 8765);

/** How to start the server, run by a shell in the repository root; `--port N` is appended (E2E_SERVE overrides). */
export const serveCommand = process.env.E2E_SERVE ?? ".venv/bin/python -m gesticulate serve";

/**
 * The server's GESTICULATE_HOME: a fresh temporary folder per run, so tests never touch the
 * user's takes. Set once in the runner process; the workers inherit it through the environment.
 */
export function e2eHome(): string {
  process.env.E2E_GESTICULATE_HOME ??= mkdtempSync(join(tmpdir(), "gesticulate-e2e-"));
  return process.env.E2E_GESTICULATE_HOME;
}
