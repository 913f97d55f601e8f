/**
 * End-to-end tests of the app against the real backend.
 *
 * The webServer below starts `gesticulate serve` (which serves frontend/dist, so build
 * first: the root `npm run e2e` does) with GESTICULATE_HOME in a fresh temporary folder.
 * global-setup.ts speaks the test sentence with espeak-ng into build/e2e/speech.wav, which
 * the specs upload and Chromium's fake microphone plays. Overrides: E2E_PORT (default 8765),
 * E2E_SERVE (the serve command without --port, also used by the restart test),
 * E2E_SERVER_COMMAND (the whole command), CHROMIUM_PATH (default /usr/bin/chromium).
 * Browsers are never downloaded: Debian's Chromium is driven directly.
 */
import { defineConfig } from "@playwright/test";
import { e2eHome, port, serveCommand, speechWav } from "./paths";

const baseURL = `http://127.0.0.1:${port}`;
const home = e2eHome();

export const chromiumArgs = [
  "--no-sandbox",
  "--disable-quic",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
  // WebGL without a GPU: ANGLE on SwiftShader.
  "--use-angle=swiftshader",
  "--enable-unsafe-swiftshader",
  "--ignore-gpu-blocklist",
  // A microphone that plays the test sentence, granted without a prompt.
  "--use-fake-device-for-media-stream",
  "--use-fake-ui-for-media-stream",
  `--use-file-for-fake-audio-capture=${speechWav}`,
  // Uploads via setInputFiles carry no user gesture; the app would otherwise wait for a Play press.
  "--autoplay-policy=no-user-gesture-required",
];

/**
 * The page composited by the CPU (WebGL still on SwiftShader): about 3x the frame rate at the
 * default quality, but with ?quality=high the canvas read-back stalls the page for ~0.5 s per
 * call, which the screenshot steps need; so only measure.config.ts uses it, beside the default.
 */
export const softwareCompositing = "--disable-gpu-compositing";

export default defineConfig({
  testDir: "./tests",
  outputDir: "./test-results",
  globalSetup: "./global-setup.ts",
  timeout: 60_000,
  expect: { timeout: 15_000 },
  fullyParallel: false,
  workers: 1,
  retries: 0,
  forbidOnly: !!process.env.CI,
  reporter: [["list"]],
  use: {
    baseURL,
    browserName: "chromium",
    viewport: { width: 1280, height: 800 },
    screenshot: "only-on-failure",
    trace: "retain-on-failure",
    launchOptions: {
      executablePath: process.env.CHROMIUM_PATH ?? "/usr/bin/chromium",
      args: chromiumArgs,
    },
  },
  webServer: {
    command: process.env.E2E_SERVER_COMMAND ?? `cd .. && ${serveCommand} --port ${port}`,
    url: `${baseURL}/api/health`,
    env: { GESTICULATE_HOME: home },
    reuseExistingServer: false,
    timeout: 120_000,
    stdout: "ignore",
    stderr: "pipe",
  },
});
