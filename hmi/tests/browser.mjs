// Playwright helper for browser tests of the HMI (used by smoke.mjs; tests/e2e may import it):
// launches the system's Debian Chromium through playwright-core (never downloads a browser).
import { chromium } from "playwright-core";

export const CHROMIUM_PATH = process.env.CDPR_CHROMIUM ?? "/usr/bin/chromium";
export const CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"];

/** Launches Chromium; the caller closes the returned browser. */
export async function launchBrowser({ args = [] } = {}) {
  return chromium.launch({ executablePath: CHROMIUM_PATH, args: [...CHROMIUM_ARGS, ...args], headless: true });
}

/** A page of the given size that collects console errors and page errors in `page.hmiErrors`. */
export async function newHmiPage(browser, { width = 1920, height = 1080 } = {}) {
  const context = await browser.newContext({ viewport: { width, height }, deviceScaleFactor: 1 });
  const page = await context.newPage();
  page.hmiErrors = [];
  page.on("pageerror", (error) => page.hmiErrors.push(`page error: ${error.message}`));
  page.on("console", (message) => {
    if (message.type() === "error") page.hmiErrors.push(`console: ${message.text()}`);
  });
  return page;
}

/** Waits until the HMI reports a connection to the gateway ("Connected" in the status bar). */
export async function waitForConnected(page, timeoutMs = 15_000) {
  await page.waitForSelector('[data-testid="connection-state"][data-phase="connected"]', { timeout: timeoutMs });
}

/**
 * Counts the pixels of a PNG screenshot of an element that differ from its background colour
 * (taken from the corner pixel). Decodes the PNG inside the page itself (no image library).
 */
export async function nonBackgroundPixels(page, selector, tolerance = 24) {
  const element = await page.waitForSelector(selector, { state: "visible" });
  const png = await element.screenshot({ type: "png" });
  return page.evaluate(
    async ({ base64, tolerance }) => {
      const blob = await (await fetch(`data:image/png;base64,${base64}`)).blob();
      const bitmap = await createImageBitmap(blob);
      const canvas = new OffscreenCanvas(bitmap.width, bitmap.height);
      const context = canvas.getContext("2d");
      context.drawImage(bitmap, 0, 0);
      const { data } = context.getImageData(0, 0, bitmap.width, bitmap.height);
      const [r0, g0, b0] = [data[0], data[1], data[2]];
      let count = 0;
      for (let i = 0; i < data.length; i += 4) {
        if (Math.abs(data[i] - r0) + Math.abs(data[i + 1] - g0) + Math.abs(data[i + 2] - b0) > tolerance) count++;
      }
      return { count, total: bitmap.width * bitmap.height, width: bitmap.width, height: bitmap.height };
    },
    { base64: png.toString("base64"), tolerance },
  );
}

/**
 * Drags an on-screen joystick (data-testid) by a fraction of its radius with the mouse and holds
 * it there; returns a function that releases it. fx: right, fy: up, both in [-1, 1].
 */
export async function dragJoystick(page, testId, fx, fy) {
  const box = await page.locator(`[data-testid="${testId}"]`).boundingBox();
  const cx = box.x + box.width / 2;
  const cy = box.y + box.height / 2;
  const radius = Math.min(box.width, box.height) / 2 - 4;
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx + fx * radius, cy - fy * radius, { steps: 5 });
  return async () => {
    await page.mouse.up();
  };
}
