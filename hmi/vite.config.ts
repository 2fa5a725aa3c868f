// Vite: builds the HMI into dist/ (served by cdpr-gateway --hmi-dir hmi/dist) and runs the vitest
// unit tests (tests/*.test.ts, node environment, no browser).
import { defineConfig } from "vitest/config";

export default defineConfig({
  // Relative asset paths: the gateway may serve the HMI below any path.
  base: "./",
  build: {
    outDir: "dist",
    emptyOutDir: true,
    target: "es2022",
    sourcemap: false,
    // three.js alone is ~600 kB minified; one chunk for an operator panel on the local network.
    chunkSizeWarningLimit: 1500,
  },
  server: {
    host: "127.0.0.1",
  },
  test: {
    include: ["tests/**/*.test.ts"],
    environment: "node",
    // Light on the shared 2-core machine.
    pool: "threads",
    maxWorkers: 1,
    fileParallelism: false,
  },
});
