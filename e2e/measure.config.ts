/**
 * The measurements (not part of the default e2e run): `npm run measure --workspace e2e`.
 * Same server, browser and flags as playwright.config.ts; MEASURE_WAV picks the speech
 * (default: the 64 s BEAT2 take in ../shared/data, read in place, never copied).
 * Two projects: the e2e flags (WebGL and the page compositor on SwiftShader), then the same
 * with --disable-gpu-compositing (WebGL on SwiftShader, the page composited by the CPU);
 * the second reuses the first one's take.
 */
import { defineConfig } from "@playwright/test";
import base, { chromiumArgs, softwareCompositing } from "./playwright.config";

export default defineConfig({
  ...base,
  testDir: "./measure",
  timeout: 900_000,
  projects: [
    { name: "gpu-compositing", use: { ...base.use, launchOptions: { ...base.use?.launchOptions, args: chromiumArgs } } },
    {
      name: "software-compositing",
      dependencies: ["gpu-compositing"],
      use: { ...base.use, launchOptions: { ...base.use?.launchOptions, args: [...chromiumArgs, softwareCompositing] } },
    },
  ],
});
