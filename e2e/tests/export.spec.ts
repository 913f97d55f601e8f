/// <reference path="../../frontend/test/gltf-validator.d.ts" />
/**
 * Takes that leave the app: the GLB download (canonical skeleton and a character, through
 * GET /api/takes/{id}/glb, checked by gltf-validator) and "Download video", recorded in the
 * page and decoded with PyAV: a video and an audio stream, the take's duration within 0.2 s.
 */
import { execFileSync } from "node:child_process";
import { mkdirSync, readFileSync } from "node:fs";
import { resolve } from "node:path";
import { expect, test } from "@playwright/test";
import { validateBytes } from "gltf-validator";
import { openViewer, repoRoot, speechWav, state, waitForTake } from "./hook";

test.describe.configure({ timeout: 400_000 });

const outDir = resolve(repoRoot, "build/e2e");

/** Streams and duration of a media file, by PyAV (the venv's): the end of the last decoded frame of each stream. */
function probe(path: string): { video: number; audio: number; duration: number; frames: number; sizes: [number, number][] } {
  const script = `
import av, json, sys
c = av.open(sys.argv[1])
end, frames, sizes = 0.0, 0, set()
for frame in c.decode(*c.streams):
    if isinstance(frame, av.VideoFrame):
        sizes.add((frame.width, frame.height))
    t = float(frame.time or 0)
    d = frame.samples / frame.sample_rate if isinstance(frame, av.AudioFrame) else 0.0
    end = max(end, t + d)
    frames += isinstance(frame, av.VideoFrame)
print(json.dumps({"video": len(c.streams.video), "audio": len(c.streams.audio), "duration": end, "frames": frames, "sizes": sorted(sizes)}))
`;
  return JSON.parse(execFileSync(resolve(repoRoot, ".venv/bin/python"), ["-c", script, path], { encoding: "utf8" })) as never;
}

test("a take downloads as GLB (validator-clean) and as a WebM video with its speech", async ({ page }) => {
  mkdirSync(outDir, { recursive: true });
  const errors = await openViewer(page, "/");
  await expect.poll(async () => (await state(page)).character, { timeout: 30_000 }).toBe("mannequin-f");
  await page.setInputFiles("#audio-input", speechWav);
  const takeId = await waitForTake(page, 300_000);
  const take = (await (await page.request.get(`/api/takes/${takeId}`)).json()) as { duration: number };

  // The API route is documented beside /bvh.
  const openapi = (await (await page.request.get("/openapi.json")).json()) as { paths: Record<string, unknown> };
  expect(Object.keys(openapi.paths)).toContain("/api/takes/{take_id}/glb");

  // The GLB link carries the character on the stage; the canonical skeleton from the API too.
  await expect(page.locator("#download-glb")).toHaveAttribute("href", `/api/takes/${takeId}/glb?avatar=mannequin-f`);
  const [download] = await Promise.all([page.waitForEvent("download"), page.click("#download-glb")]);
  const glbPath = resolve(outDir, "take-mannequin-f.glb");
  await download.saveAs(glbPath);
  const canonical = await page.request.get(`/api/takes/${takeId}/glb`);
  expect(canonical.headers()["content-type"]).toBe("model/gltf-binary");
  for (const [name, bytes] of [["mannequin-f", readFileSync(glbPath)], ["canonical", await canonical.body()]] as const) {
    const report = await validateBytes(new Uint8Array(bytes));
    expect(report.issues.messages.filter((m) => m.severity === 0), name).toEqual([]);
  }
  const refused = await page.request.get(`/api/takes/${takeId}/glb?avatar=nobody`);
  expect(refused.status()).toBe(422);
  expect(((await refused.json()) as { detail: string }).detail).toContain("no character 'nobody'");

  // Download video: progress, then a .webm with both streams and the take's length.
  const videoDownload = page.waitForEvent("download", { timeout: (take.duration + 60) * 1000 });
  await page.click("#download-video");
  await expect(page.locator("#video-progress")).toBeVisible();
  await expect.poll(async () => Number(await page.locator("#video-progress").getAttribute("data-fraction")), { timeout: 30_000 }).toBeGreaterThan(0.1);
  const video = await videoDownload;
  expect(video.suggestedFilename()).toMatch(/\.webm$/);
  const webm = resolve(outDir, "take.webm");
  await video.saveAs(webm);
  const info = probe(webm);
  console.log(`video: ${JSON.stringify(info)}, take ${take.duration.toFixed(2)} s`);
  expect(info.video).toBe(1);
  expect(info.audio).toBe(1);
  expect(info.frames).toBeGreaterThan(10);
  expect(info.sizes.length).toBe(1); // one frame size throughout (the pixel ratio is held while recording)
  expect(Math.abs(info.duration - take.duration)).toBeLessThan(0.2);
  await expect(page.locator("#download-video")).toBeEnabled();
  expect(errors).toEqual([]);
});
