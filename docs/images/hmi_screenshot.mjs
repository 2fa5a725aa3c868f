#!/usr/bin/env node
// Takes the HMI screenshot of the README (docs/images/hmi.png) from a running cell:
//   CDPR_SKIP_BUILD=1 ./deploy/run romp --port 8790 --domain 41 &        (prints "HMI: URL")
//   (add --lockstep on a loaded machine, where realtime drive deadlines trip; docs/images/hmi.png
//   was taken so, the cell at rest at its home pose)
//   node docs/images/hmi_screenshot.mjs --url URL --out docs/images/hmi.png
// Chromium headless (the system's, through hmi/node_modules/playwright-core) at 1600 x 1000; waits
// until the gateway is connected, the cell's data has arrived and the 3D view shows the cell.
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const { launchBrowser, newHmiPage, nonBackgroundPixels, waitForConnected } = await import(
  path.join(here, "..", "..", "hmi", "tests", "browser.mjs")
);

const args = process.argv.slice(2);
const value = (name) => {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : null;
};
const url = value("--url");
const out = value("--out") ?? path.join(here, "hmi.png");
const settleMs = Number(value("--settle-ms") ?? 4000);
if (!url) {
  console.error("usage: hmi_screenshot.mjs --url HMI_URL [--out FILE.png] [--settle-ms MS]");
  process.exit(2);
}

const browser = await launchBrowser();
try {
  const page = await newHmiPage(browser, { width: 1600, height: 1000 });
  await page.goto(url, { waitUntil: "load", timeout: 60_000 });
  await page.waitForSelector('[data-testid="scene-canvas"]', { state: "visible", timeout: 60_000 });
  await waitForConnected(page, 60_000);
  await page.waitForFunction(() => (document.querySelector('[data-testid="role"]')?.dataset.role ?? "") !== "", null, {
    timeout: 60_000,
  });
  const deadline = Date.now() + 60_000;
  let pixels = await nonBackgroundPixels(page, '[data-testid="scene-canvas"]');
  while (pixels.count < 2000 && Date.now() < deadline) {
    await page.waitForTimeout(500);
    pixels = await nonBackgroundPixels(page, '[data-testid="scene-canvas"]');
  }
  if (pixels.count < 2000) throw new Error(`the 3D view stayed blank (${pixels.count} pixels drawn)`);
  await page.waitForTimeout(settleMs);
  await page.screenshot({ path: out, fullPage: false });
  console.log(`wrote ${out} (3D view: ${pixels.count} of ${pixels.total} pixels drawn)`);
  if (page.hmiErrors.length) console.log(`page errors: ${page.hmiErrors.join("; ")}`);
} finally {
  await browser.close();
}
