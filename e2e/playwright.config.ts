/**
 * End-to-end tests of the viewer against the real backend.
 *
 * The webServer below starts `gesticulate serve` (which serves frontend/dist, so build
 * first: the root `npm run e2e` does). Overrides: E2E_PORT (default 8765),
 * E2E_SERVER_COMMAND (the whole command), CHROMIUM_PATH (default /usr/bin/chromium).
 * Browsers are never downloaded: Debian's Chromium is driven directly.
 */
import { defineConfig } from "@playwright/test";

const port = Number(process.env.E2E_PORT ?? 8765);
const baseURL = `http://127.0.0.1:${port}`;

export default defineConfig({
  testDir: "./tests",
  outputDir: "./test-results",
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
      args: [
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
      ],
    },
  },
  webServer: {
    command: process.env.E2E_SERVER_COMMAND ?? `cd .. && .venv/bin/python -m gesticulate serve --port ${port}`,
    url: `${baseURL}/api/health`,
    reuseExistingServer: false,
    timeout: 120_000,
    stdout: "ignore",
    stderr: "pipe",
  },
});
