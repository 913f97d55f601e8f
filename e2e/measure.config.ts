/**
 * The measurements (not part of the default e2e run): `npm run measure --workspace e2e`.
 * Same server, browser and flags as playwright.config.ts; MEASURE_WAV picks the speech
 * (default: the 64 s BEAT2 take in ../shared/data, read in place, never copied).
 */
import { defineConfig } from "@playwright/test";
import base from "./playwright.config";

export default defineConfig({
  ...base,
  testDir: "./measure",
  timeout: 900_000,
});
