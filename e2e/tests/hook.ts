/** Shared by the e2e specs: paths and the viewer's test hook (`window.__gesticulate`). */
import { dirname, resolve } from "node:path";
import { fileURLToPath } from "node:url";
import { expect, type Page } from "@playwright/test";
import type { ViewerState } from "../../frontend/src/testHook";

export const repoRoot = resolve(dirname(fileURLToPath(import.meta.url)), "../..");
export const imagesDir = resolve(repoRoot, "docs/images");

export type V3 = [number, number, number];

export async function state(page: Page): Promise<ViewerState> {
  return page.evaluate(() => {
    const hook = window.__gesticulate;
    if (!hook) throw new Error("window.__gesticulate is not installed");
    return hook.state();
  });
}

export async function joint(page: Page, name: string): Promise<V3> {
  const p = await page.evaluate((n) => window.__gesticulate?.jointWorldPosition(n) ?? null, name);
  if (!p) throw new Error(`no joint ${name}`);
  return p;
}

export const dist = (a: V3, b: V3): number => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);

/** Open the viewer, collecting page errors; resolves once the sample list is in. */
export async function openViewer(page: Page): Promise<string[]> {
  const errors: string[] = [];
  page.on("pageerror", (e) => errors.push(`pageerror: ${e.message}`));
  page.on("console", (m) => {
    if (m.type() === "error") errors.push(`console: ${m.text()}`);
  });
  await page.goto("/");
  await expect(page.locator("#sample-list")).toHaveAttribute("data-loaded", "true");
  await expect(page.locator("#server-status")).toHaveAttribute("data-ok", "true");
  return errors;
}
