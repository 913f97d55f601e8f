/// <reference types="vitest/config" />
import { fileURLToPath } from "node:url";
import { defineConfig } from "vite";

const sharedDir = fileURLToPath(new URL("../shared", import.meta.url));

export default defineConfig({
  // The FastAPI app serves frontend/dist at "/", and the API lives at /api on the same origin.
  base: "/",
  resolve: {
    alias: { "@shared": sharedDir },
  },
  server: {
    fs: { allow: [".", sharedDir] },
    // `npm run dev` talks to a locally running backend (gesticulate serve --port 8000).
    proxy: { "/api": { target: "http://127.0.0.1:8000", ws: true } },  // ws: live mode's /api/live
  },
  build: {
    outDir: "dist",
    emptyOutDir: true,
    chunkSizeWarningLimit: 1024,
  },
  test: {
    environment: "node",
    include: ["test/**/*.test.ts"],
  },
});
