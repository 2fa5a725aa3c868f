#!/usr/bin/env node
// Smoke test of a running HMI: opens URL in Debian Chromium (playwright-core), waits for the 3D
// canvas, checks that it is not blank (counts pixels that differ from the background in a
// screenshot) and saves a screenshot of the whole page. Starts nothing itself.
//
//   node hmi/tests/smoke.mjs URL SCREENSHOT.png [--min-pixels N] [--timeout-ms T] [--require-connected]
//                                             [--width W --height H]
//
// Exit status 0 when the canvas has at least N (default 2000) non-background pixels and, with
// --require-connected, the HMI connected to the gateway; 1 otherwise; 2 on bad usage.
// Prints one JSON line with the findings.
import { launchBrowser, newHmiPage, nonBackgroundPixels, waitForConnected } from "./browser.mjs";

function parseArgs(argv) {
  const options = { minPixels: 2000, timeoutMs: 20_000, requireConnected: false, width: 1920, height: 1080 };
  const positional = [];
  for (let i = 0; i < argv.length; ++i) {
    const arg = argv[i];
    const next = () => {
      if (i + 1 >= argv.length) throw new Error(`${arg} needs a value`);
      return argv[++i];
    };
    if (arg === "--min-pixels") options.minPixels = Number(next());
    else if (arg === "--timeout-ms") options.timeoutMs = Number(next());
    else if (arg === "--require-connected") options.requireConnected = true;
    else if (arg === "--width") options.width = Number(next());
    else if (arg === "--height") options.height = Number(next());
    else if (arg.startsWith("--")) throw new Error(`unknown option ${arg}`);
    else positional.push(arg);
  }
  if (positional.length !== 2) throw new Error("expected URL and SCREENSHOT");
  [options.url, options.screenshot] = positional;
  return options;
}

let options;
try {
  options = parseArgs(process.argv.slice(2));
} catch (error) {
  console.error(`smoke.mjs: ${error.message}\nusage: node smoke.mjs URL SCREENSHOT.png [--min-pixels N] [--timeout-ms T] [--require-connected] [--width W --height H]`);
  process.exit(2);
}

const result = { url: options.url.replace(/([?&]token=)[^&]*/, "$1***"), ok: false };
const browser = await launchBrowser();
try {
  const page = await newHmiPage(browser, { width: options.width, height: options.height });
  await page.goto(options.url, { waitUntil: "load", timeout: options.timeoutMs });
  await page.waitForSelector('[data-testid="scene-canvas"]', { state: "visible", timeout: options.timeoutMs });
  if (options.requireConnected) {
    await waitForConnected(page, options.timeoutMs);
  }
  // Give the scene time to receive the geometry and a few snapshots.
  const deadline = Date.now() + options.timeoutMs;
  let pixels = await nonBackgroundPixels(page, '[data-testid="scene-canvas"]');
  while (pixels.count < options.minPixels && Date.now() < deadline) {
    await page.waitForTimeout(500);
    pixels = await nonBackgroundPixels(page, '[data-testid="scene-canvas"]');
  }
  await page.waitForTimeout(300);
  await page.screenshot({ path: options.screenshot, fullPage: false });
  result.canvas = pixels;
  result.connection = await page.locator('[data-testid="connection-state"]').textContent().catch(() => null);
  result.errors = page.hmiErrors;
  result.ok = pixels.count >= options.minPixels;
} catch (error) {
  result.error = String(error?.message ?? error);
} finally {
  await browser.close();
}
console.log(JSON.stringify(result));
process.exit(result.ok ? 0 : 1);
