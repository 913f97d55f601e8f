import { spawn, type ChildProcess } from "node:child_process";
import { readFileSync } from "node:fs";
import { expect, test } from "@playwright/test";
import { e2eHome, port, serveCommand } from "../paths";
import { collectErrors, repoRoot, speechWav, state, waitForTake } from "./hook";

test.describe.configure({ timeout: 300_000 });

/** Start `gesticulate serve` on `p` with the e2e run's GESTICULATE_HOME; resolves when it answers. */
async function startServer(p: number): Promise<ChildProcess> {
  // `exec` so that the shell becomes the server and stopping the child stops the server.
  const child = spawn(`exec ${serveCommand} --port ${p}`, {
    shell: true,
    cwd: repoRoot,
    env: { ...process.env, GESTICULATE_HOME: e2eHome() },
    stdio: ["ignore", "ignore", "pipe"],
  });
  let stderr = "";
  child.stderr?.on("data", (d: Buffer) => (stderr += d.toString()));
  const deadline = Date.now() + 120_000;
  while (Date.now() < deadline) {
    if (child.exitCode !== null) throw new Error(`server exited: ${stderr}`);
    try {
      if ((await fetch(`http://127.0.0.1:${p}/api/health`)).ok) return child;
    } catch {
      // not up yet
    }
    await new Promise((r) => setTimeout(r, 300));
  }
  child.kill();
  throw new Error(`server on ${p} did not start: ${stderr}`);
}

async function stopServer(child: ChildProcess): Promise<void> {
  if (child.exitCode !== null) return;
  const gone = new Promise((r) => child.once("exit", r));
  child.kill("SIGTERM");
  await gone;
}

test("the history of takes survives a server restart", async ({ page, request }) => {
  // A take made through the API of the run's server.
  const res = await request.post("/api/takes", {
    multipart: { audio: { name: "restart.wav", mimeType: "audio/wav", buffer: readFileSync(speechWav) }, style: "calm" },
  });
  expect(res.status()).toBe(202);
  const { id } = (await res.json()) as { id: string };
  await expect
    .poll(async () => ((await (await request.get(`/api/takes/${id}`)).json()) as { status: string }).status, { timeout: 180_000, intervals: [1000] })
    .toBe("done");

  // A second server process on the same GESTICULATE_HOME, started and stopped twice.
  const other = port + 1;
  for (let round = 0; round < 2; round++) {
    const server = await startServer(other);
    try {
      const list = (await (await fetch(`http://127.0.0.1:${other}/api/takes`)).json()) as { takes: { id: string; status: string }[] };
      expect(list.takes.find((t) => t.id === id)?.status).toBe("done");
      if (round === 1) {
        // The app on the restarted server lists the take and plays it.
        const errors = collectErrors(page);
        await page.goto(`http://127.0.0.1:${other}/#takes`);
        const row = page.locator(`#take-list button.take[data-id="${id}"]`);
        await expect(row).toBeVisible();
        await expect(row.locator(".name")).toHaveText("restart.wav");
        await row.click();
        expect(await waitForTake(page, 30_000)).toBe(id);
        await expect.poll(async () => (await state(page)).audioTime ?? 0, { timeout: 20_000 }).toBeGreaterThan(0.5);
        expect(errors).toEqual([]);
      }
    } finally {
      await stopServer(server);
    }
  }
});
