#!/usr/bin/env node
// Browser steps of the HMI end-to-end tests (tests/e2e/hmi_e2e_test.cpp starts this script as a
// child process with a bounded timeout while it watches the cell over DDS). One step per run:
//
//   node tests/e2e/hmi_steps.mjs STEP --url http://127.0.0.1:PORT/ --screenshots DIR [--gcode FILE]
//        [--hold-ms MS] [--after-ms MS] [--stop-timeout-ms MS] [--timeout-ms MS]
//   token: $CDPR_E2E_TOKEN (kept out of the command line); Chromium: $CDPR_CHROMIUM or /usr/bin/chromium
//
// Steps:
//   render      page loads, connects, the 3D canvas is not blank, cables in tension colours
//   joystick    waits until the HMI shows the cell ready (safety OPERATIONAL), holds Space (dead-man)
//               and drags the planar joystick to +x; once the HMI shows "You have control" and the
//               cell in manual control (MotionStatus TELEOP) it holds for --hold-ms more, then lets
//               go of Space with the stick still deflected, waits until the HMI shows the motion
//               ended (MotionStatus IDLE) and the displayed pose still for --after-ms (at most
//               --stop-timeout-ms after the release), then releases the stick
//   estop       waits until the HMI shows the cell ready, clicks the e-stop, waits for the safety
//               panel to show a stop and its causes; the e-stop cause readable at 1366x768 and
//               1920x1080 (see causeLayout)
//   cause       waits until the safety panel lists a cause containing --expect-cause, then checks
//               it is readable at both sizes (a killed service: tests/e2e/hmi_e2e_test.cpp)
//   gcode-error puts the text of --gcode into the editor, "Send edited", waits for the error line
//   viewer      (viewer token) every operator control disabled, read-only note, e-stop enabled;
//               then tries the dead-man + joystick anyway (the test checks nothing moves)
//
// Output: JSON lines on stdout: {"event": NAME, "t_ms": Date.now(), ...} at each action (the test
// lines them up with its DDS samples by wall clock), then one {"result": {...}, "ok": bool}.
// Exit status 0 when ok, 1 when a check failed, 2 on bad usage.
import { readFileSync, mkdirSync } from "node:fs";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
// The HMI's own helper (imports playwright-core from hmi/node_modules).
const { launchBrowser, newHmiPage, nonBackgroundPixels, waitForConnected, dragJoystick } = await import(
  path.join(here, "..", "..", "hmi", "tests", "browser.mjs")
);

const LEVEL_COLOURS = { ok: [0x2e, 0xcc, 0x71], near: [0xff, 0xb0, 0x00], limit: [0xff, 0x3b, 0x30] };
const STEPS = new Set(["render", "joystick", "estop", "gcode-error", "viewer", "cause"]);

function parseArgs(argv) {
  const options = { holdMs: 3000, afterMs: 500, stopTimeoutMs: 20_000, timeoutMs: 90_000, gcode: null, url: null, screenshots: null, expectCause: null };
  const positional = [];
  for (let i = 0; i < argv.length; ++i) {
    const arg = argv[i];
    const next = () => {
      if (i + 1 >= argv.length) throw new Error(`${arg} needs a value`);
      return argv[++i];
    };
    if (arg === "--url") options.url = next();
    else if (arg === "--screenshots") options.screenshots = next();
    else if (arg === "--gcode") options.gcode = next();
    else if (arg === "--hold-ms") options.holdMs = Number(next());
    else if (arg === "--after-ms") options.afterMs = Number(next());
    else if (arg === "--stop-timeout-ms") options.stopTimeoutMs = Number(next());
    else if (arg === "--timeout-ms") options.timeoutMs = Number(next());
    else if (arg === "--expect-cause") options.expectCause = next();
    else if (arg.startsWith("--")) throw new Error(`unknown option ${arg}`);
    else positional.push(arg);
  }
  if (positional.length !== 1 || !STEPS.has(positional[0])) throw new Error(`expected one STEP of ${[...STEPS].join(", ")}`);
  if (!options.url || !options.screenshots) throw new Error("--url and --screenshots are required");
  if (positional[0] === "gcode-error" && !options.gcode) throw new Error("gcode-error needs --gcode FILE");
  if (positional[0] === "cause" && !options.expectCause) throw new Error("cause needs --expect-cause TEXT");
  options.step = positional[0];
  return options;
}

let options;
try {
  options = parseArgs(process.argv.slice(2));
} catch (error) {
  console.error(`hmi_steps.mjs: ${error.message}`);
  process.exit(2);
}

const emit = (event, extra = {}) => console.log(JSON.stringify({ event, t_ms: Date.now(), ...extra }));
const testId = (id) => `[data-testid="${id}"]`;
mkdirSync(options.screenshots, { recursive: true });
const shot = async (page, name) => {
  const file = path.join(options.screenshots, `${name}.png`);
  await page.screenshot({ path: file, fullPage: false });
  return file;
};

// Pixels of the 3D canvas close to each tension colour (cables are unlit lines in those colours).
async function cablePixels(page) {
  return page.evaluate(
    ({ selector, colours }) => {
      const source = document.querySelector(selector);
      const canvas = new OffscreenCanvas(source.width, source.height);
      const context = canvas.getContext("2d");
      context.drawImage(source, 0, 0);
      const { data } = context.getImageData(0, 0, source.width, source.height);
      const counts = Object.fromEntries(Object.keys(colours).map((k) => [k, 0]));
      for (let i = 0; i < data.length; i += 4) {
        for (const [level, [r, g, b]] of Object.entries(colours)) {
          if (Math.abs(data[i] - r) + Math.abs(data[i + 1] - g) + Math.abs(data[i + 2] - b) < 36) counts[level]++;
        }
      }
      return counts;
    },
    { selector: testId("scene-canvas"), colours: LEVEL_COLOURS },
  );
}

// Bounded reads of elements that exist once the page is up (generous: Chromium renders in software
// and shares 2 cores with the cell).
const READ_TIMEOUT_MS = 10_000;
const text = async (page, id) => (await page.locator(testId(id)).textContent({ timeout: READ_TIMEOUT_MS }).catch(() => null))?.trim() ?? null;

async function openHmi(browser) {
  const page = await newHmiPage(browser, { width: 1920, height: 1080 });
  const token = process.env.CDPR_E2E_TOKEN ?? "";
  const url = new URL(options.url);
  if (token) url.searchParams.set("token", token);
  await page.goto(url.toString(), { waitUntil: "load", timeout: options.timeoutMs });
  emit("loaded");
  await page.waitForSelector(testId("scene-canvas"), { state: "visible", timeout: options.timeoutMs });
  await waitForConnected(page, options.timeoutMs);
  emit("connected", { role: await text(page, "role") });
  return page;
}

// Waits until the safety panel shows data from the cell (a snapshot arrived).
async function waitForCellData(page) {
  await page
    .waitForFunction((sel) => (document.querySelector(sel)?.dataset.role ?? "") !== "", testId("role"), { timeout: options.timeoutMs })
    .catch(() => {});
  await page
    .waitForFunction((sel) => document.querySelector(sel)?.dataset.state !== "SAFETY_STATE_UNKNOWN", testId("safety-state"), {
      timeout: options.timeoutMs,
    })
    .catch(() => {});
}

// The HMI's own view of the cell (window.cdprHmi, set by main.ts): what the operator sees.
const hmiView = (page) =>
  page
    .evaluate(() => {
      const snapshot = window.cdprHmi?.state?.snapshot ?? null;
      const session = window.cdprHmi?.state?.session ?? null;
      return {
        safety: snapshot?.safety?.state ?? null,
        motion: snapshot?.motion?.state ?? null,
        motion_error: snapshot?.motion?.error?.text ?? null,
        position: snapshot?.pose_estimate?.position ?? null,
        lease_held_by_you: session?.lease_held_by_you ?? false,
        lease_text: document.querySelector('[data-testid="lease-state"]')?.textContent?.trim() ?? null,
        motion_text: document.querySelector('[data-testid="motion-state"]')?.textContent?.trim() ?? null,
      };
    })
    .catch(() => null);

// Waits (bounded) until `predicate(view)` holds for the HMI's view; returns the last view and
// whether it held. Polls at 50 ms: the conditions are set by snapshots that come at 50 Hz.
async function waitForView(page, predicate, timeoutMs) {
  const deadline = Date.now() + timeoutMs;
  let view = await hmiView(page);
  while (!(view && predicate(view)) && Date.now() < deadline) {
    await page.waitForTimeout(50);
    view = await hmiView(page);
  }
  return { view, ok: Boolean(view && predicate(view)) };
}

// [m] The displayed position stays this close for `stillMs`: the platform is still (it may sway
// by a few millimetres after a stop).
const STILL_DISTANCE = 0.004;

// Waits (bounded) until the HMI's displayed position stays within STILL_DISTANCE for `stillMs`.
async function waitForStill(page, stillMs, timeoutMs) {
  const deadline = Date.now() + timeoutMs;
  let anchor = (await hmiView(page))?.position ?? null;
  let since = Date.now();
  while (Date.now() < deadline) {
    await page.waitForTimeout(50);
    const position = (await hmiView(page))?.position ?? null;
    if (!position || !anchor || Math.hypot(position.x - anchor.x, position.y - anchor.y, position.z - anchor.z) > STILL_DISTANCE) {
      anchor = position;
      since = Date.now();
    } else if (Date.now() - since >= stillMs) {
      return true;
    }
  }
  return false;
}

// The safety panel shows the cell ready for motion (SafetyState NORMAL is OPERATIONAL in the HMI).
async function waitForSafetyReady(page, timeoutMs) {
  return page
    .waitForFunction((sel) => document.querySelector(sel)?.dataset.state === "SAFETY_STATE_OPERATIONAL", testId("safety-state"), {
      timeout: timeoutMs,
    })
    .then(() => true)
    .catch(() => false);
}

async function stepRender(page, result) {
  await waitForCellData(page);
  const deadline = Date.now() + options.timeoutMs;
  let pixels = await nonBackgroundPixels(page, testId("scene-canvas"));
  let cables = await cablePixels(page);
  let levels = null;
  const coloured = () => cables.ok + cables.near + cables.limit;
  while ((pixels.count < 2000 || coloured() < 50) && Date.now() < deadline) {
    await page.waitForTimeout(500);
    pixels = await nonBackgroundPixels(page, testId("scene-canvas"));
    cables = await cablePixels(page);
  }
  levels = await page.locator(testId("scene-canvas")).getAttribute("data-cable-levels").catch(() => null);
  result.canvas = pixels;
  result.cable_pixels = cables;
  result.cable_levels = levels;
  result.safety_state = await page.locator(testId("safety-state")).getAttribute("data-state");
  result.cell = await text(page, "cell-name");
  result.screenshot = await shot(page, "01-render");
  const problems = [];
  if (pixels.count < 2000) problems.push(`3D canvas nearly blank: ${pixels.count} non-background pixels`);
  if (coloured() < 50) problems.push(`no cable in a tension colour on the canvas: ${JSON.stringify(cables)}`);
  if (levels !== null && levels.split(" ").every((l) => l === "unknown")) problems.push(`every cable level unknown: ${levels}`);
  return problems;
}

async function holdDeadManKey(page) {
  // Keyboard focus on the page body (not the editor) so Space is the dead-man.
  await page.evaluate(() => {
    (document.activeElement instanceof HTMLElement ? document.activeElement : document.body).blur();
    document.body.focus();
  });
  await page.keyboard.down("Space");
}

async function stepJoystick(page, result) {
  await waitForCellData(page);
  const problems = [];
  // The controls are enabled once the session (role) arrived.
  const enabled = await page
    .waitForFunction((sel) => document.querySelector(sel)?.disabled === false, testId("deadman"), { timeout: options.timeoutMs })
    .then(() => true)
    .catch(() => false);
  if (!enabled) problems.push(`the dead-man button stays disabled for the operator (role: ${await text(page, "role")})`);
  // An operator moves the cell once it shows ready: the trajectory refuses teleop otherwise.
  result.ready_before = await waitForSafetyReady(page, options.timeoutMs);
  emit("ready_shown", { shown: result.ready_before });
  if (!result.ready_before) {
    problems.push(`the HMI does not show the cell ready before the drag (safety: "${await text(page, "safety-state")}")`);
  }
  await holdDeadManKey(page);
  emit("deadman_down");
  const release = await dragJoystick(page, "joystick", 0.9, 0);
  emit("drag_start", { direction: [1, 0, 0] });
  // The observable start of the motion: the gateway gave us the lease and cdpr-trajectory went into
  // teleop (MotionStatus TELEOP in the snapshot).
  // (What the page shows: "You have control" in the teleop panel and the cell in manual control.)
  const inControl = (v) => v.lease_held_by_you && /you have control/i.test(v.lease_text ?? "") && v.motion === "MOTION_STATE_TELEOP";
  const active = await waitForView(page, inControl, options.stopTimeoutMs);
  emit("teleop_active", { shown: active.ok, position: active.view?.position ?? null });
  result.lease_while_held = active.view?.lease_text ?? null;
  result.motion_while_held = active.view?.motion_text ?? null;
  result.twist_sent = await text(page, "teleop-twist");
  result.view_while_held = active.view;
  const heldFrom = Date.now();
  result.screenshot_drag = await shot(page, "02-joystick-drag");
  await page.waitForTimeout(Math.max(0, options.holdMs - (Date.now() - heldFrom)));
  // Let go while the cell follows the stick (a stalled page may have let the gateway's lease time
  // out a moment ago; it takes the lease again with the next input): the release must stop a motion.
  const moving = await waitForView(page, inControl, options.stopTimeoutMs);
  result.view_before_release = moving.view;
  await page.keyboard.up("Space");
  emit("deadman_up", { teleop_shown: moving.ok });
  // The dead-man alone must end the motion: the stick stays deflected until the HMI shows the
  // motion over (teleop stopped, MotionStatus IDLE).
  const releasedAt = Date.now();
  const ended = await waitForView(page, (v) => v.motion === "MOTION_STATE_IDLE", options.stopTimeoutMs);
  emit("motion_ended", { shown: ended.ok, motion: ended.view?.motion ?? null });
  // Then the platform itself settles (a suspended platform sways after a stop): the displayed pose
  // still for --after-ms, at most until --stop-timeout-ms after the release.
  result.settled = await waitForStill(page, options.afterMs, Math.max(0, options.stopTimeoutMs - (Date.now() - releasedAt)));
  emit("platform_still", { shown: result.settled });
  result.twist_after_release = await text(page, "teleop-twist");
  result.view_after_release = await hmiView(page);
  await release();
  emit("drag_end");
  result.screenshot_released = await shot(page, "03-joystick-released");
  if (!/you have control/i.test(result.lease_while_held ?? "")) {
    problems.push(`the HMI did not get the teleop lease while the dead-man was held (lease text: ${result.lease_while_held})`);
  }
  if (!active.ok) {
    problems.push(
      `the cell did not go into manual control while the dead-man was held (motion "${result.motion_while_held}", ` +
        `error "${active.view?.motion_error ?? ""}", messages "${await text(page, "messages")}")`,
    );
  }
  if (!ended.ok) problems.push(`the HMI did not show the motion ended after the dead-man release (motion ${ended.view?.motion})`);
  const moved = (a, b) => (a && b ? Math.hypot(b.x - a.x, b.y - a.y, b.z - a.z) : null);
  result.hmi_displacement_m = moved(active.view?.position, result.view_before_release?.position);
  return problems;
}

async function stepEstop(page, result) {
  await waitForCellData(page);
  const button = page.locator(testId("estop"));
  const problems = [];
  // The e-stop's own effect is measured from a cell that shows ready.
  result.ready_before = await waitForSafetyReady(page, options.timeoutMs);
  emit("ready_shown", { shown: result.ready_before });
  if (!result.ready_before) problems.push(`the HMI does not show the cell ready before the click ("${await text(page, "safety-state")}")`);
  if (await button.isDisabled({ timeout: options.timeoutMs })) problems.push("the e-stop button is disabled");
  // The HMI acts on pointerdown, before click() returns: the reference time is taken before it.
  emit("estop_pressing");
  await button.click({ timeout: options.timeoutMs });
  emit("estop_clicked");
  result.feedback = await text(page, "estop-feedback");
  const shown = await page
    .waitForFunction(
      (sel) => ["SAFETY_STATE_STOPPED", "SAFETY_STATE_STOPPING"].includes(document.querySelector(sel)?.dataset.state ?? ""),
      testId("safety-state"),
      { timeout: options.timeoutMs },
    )
    .then(() => true)
    .catch(() => false);
  emit("stop_shown", { shown });
  // Causes arrive with the state; give the list a moment to fill.
  await page
    .waitForFunction((sel) => document.querySelectorAll(`${sel} li:not(.none)`).length > 0, testId("safety-causes"), { timeout: 20_000 })
    .catch(() => {});
  result.safety_state = await page.locator(testId("safety-state")).getAttribute("data-state");
  result.safety_text = await text(page, "safety-state");
  result.category = await text(page, "safety-category");
  result.causes = await page.locator(`${testId("safety-causes")} li:not(.none)`).allTextContents();
  result.screenshot = await shot(page, "04-estop");
  result.layout = await causeLayout(page, "Operator e-stop pressed by", problems, "04-estop");
  if (!shown) problems.push(`the safety panel did not show a stop (data-state ${result.safety_state}, text "${result.safety_text}")`);
  if (result.causes.length === 0) problems.push("the safety panel lists no cause after the e-stop");
  return problems;
}

// The cause containing `expected` at the two screens an operator has (a 1366x768 laptop, a
// 1920x1080 panel PC): its text inside the viewport without scrolling, inside the safety panel's
// box, not under the e-stop, with the time it began, and the stop type and what is needed to resume
// shown too. Returns the figures per size and pushes what is wrong onto `problems`.
async function causeLayout(page, expected, problems, shotName) {
  const sizes = {};
  for (const [width, height] of [[1366, 768], [1920, 1080]]) {
    await page.setViewportSize({ width, height });
    await page.waitForTimeout(600);  // layout and a render of the panel
    const r = await page.evaluate((expected) => {
      const q = (id) => document.querySelector(`[data-testid="${id}"]`);
      const box = (e) => {
        const b = e.getBoundingClientRect();
        return { left: b.left, top: b.top, right: b.right, bottom: b.bottom };
      };
      const items = [...document.querySelectorAll('[data-testid="safety-causes"] li')];
      const li = items.find((e) => e.textContent.includes(expected));
      if (!li) return { found: false, texts: items.map((e) => e.textContent) };
      const textElement = li.querySelector(".cause-text") ?? li;
      const t = box(textElement);
      const panel = box(q("safety-panel"));
      const estop = box(q("estop"));
      const inside = (a, o) => a.left >= o.left - 0.5 && a.right <= o.right + 0.5 && a.top >= o.top - 0.5 && a.bottom <= o.bottom + 0.5;
      const overlap = (a, o) => !(a.right <= o.left || a.left >= o.right || a.bottom <= o.top || a.top >= o.bottom);
      const resume = q("safety-resume");
      return {
        found: true,
        text: textElement.textContent,
        meta: li.querySelector(".cause-meta")?.textContent ?? "",
        box: t,
        in_viewport: t.left >= 0 && t.top >= 0 && t.right <= window.innerWidth && t.bottom <= window.innerHeight,
        in_panel: inside(t, panel),
        under_estop: overlap(t, estop),
        clipped: textElement.scrollWidth > textElement.clientWidth + 1 || textElement.scrollHeight > textElement.clientHeight + 1,
        category: q("safety-category")?.textContent ?? "",
        category_in_viewport: (() => {
          const c = box(q("safety-category"));
          return c.bottom <= window.innerHeight && c.top >= 0 && !overlap(c, estop);
        })(),
        resume: resume?.textContent ?? "",
        resume_in_viewport: resume ? box(resume).bottom <= window.innerHeight && box(resume).top >= 0 : false,
      };
    }, expected);
    const size = `${width}x${height}`;
    r.screenshot = await shot(page, `${shotName}-${size}`);
    sizes[size] = r;
    if (!r.found) {
      problems.push(`${size}: no cause containing "${expected}" in the safety panel (${JSON.stringify(r.texts)})`);
      continue;
    }
    if (!r.in_viewport) problems.push(`${size}: the cause "${r.text}" is outside the viewport (${JSON.stringify(r.box)})`);
    if (!r.in_panel) problems.push(`${size}: the cause "${r.text}" overflows the safety panel`);
    if (r.under_estop) problems.push(`${size}: the cause "${r.text}" lies under the e-stop button`);
    if (r.clipped) problems.push(`${size}: the cause "${r.text}" is clipped`);
    if (!r.meta.includes("since")) problems.push(`${size}: the cause does not say when it began ("${r.meta}")`);
    if (!r.category || !r.category_in_viewport) problems.push(`${size}: the stop type is not readable ("${r.category}")`);
    if (!r.resume || !r.resume_in_viewport) problems.push(`${size}: what is needed to resume is not shown ("${r.resume}")`);
  }
  return sizes;
}

async function stepCause(page, result) {
  await waitForCellData(page);
  const problems = [];
  const listed = await page
    .waitForFunction(
      ([sel, expected]) => [...document.querySelectorAll(`${sel} li`)].some((e) => e.textContent.includes(expected)),
      [testId("safety-causes"), options.expectCause],
      { timeout: options.timeoutMs },
    )
    .then(() => true)
    .catch(() => false);
  emit("cause_shown", { shown: listed });
  result.causes = await page.locator(`${testId("safety-causes")} li:not(.none)`).allTextContents();
  result.layout = await causeLayout(page, options.expectCause, problems, "05-cause");
  if (!listed) problems.push(`the safety panel never listed a cause containing "${options.expectCause}"`);
  return problems;
}

async function stepGcodeError(page, result) {
  await waitForCellData(page);
  const program = readFileSync(options.gcode, "utf8");
  const problems = [];
  const editor = page.locator(testId("program-editor"));
  await editor.fill(program);
  const send = page.locator(testId("program-send"));
  if (await send.isDisabled()) problems.push("'Send edited' is disabled for the operator");
  await send.click({ timeout: options.timeoutMs });
  emit("program_sent", { bytes: program.length });
  const shown = await page
    .waitForSelector(`${testId("program-error")}:not([hidden])`, { state: "visible", timeout: options.timeoutMs })
    .then(() => true)
    .catch(() => false);
  await page.waitForTimeout(300);
  result.error_text = await text(page, "program-error");
  result.error_line_mark = await page.locator(testId("program-error-line")).getAttribute("data-line", { timeout: READ_TIMEOUT_MS }).catch(() => null);
  result.status = await text(page, "program-status");
  result.motion_state = await text(page, "motion-state");
  result.screenshot = await shot(page, "05-gcode-error");
  if (!shown) problems.push(`no program error shown after sending ${path.basename(options.gcode)} (status "${result.status}")`);
  return problems;
}

async function stepViewer(page, result) {
  await waitForCellData(page);
  await page.waitForTimeout(500);
  const disabled = async (id) => page.locator(testId(id)).first().isDisabled({ timeout: READ_TIMEOUT_MS }).catch(() => null);
  result.role = await text(page, "role");
  result.read_only_note_visible = await page.locator(testId("read-only-note")).isVisible();
  result.joystick_aria_disabled = await page.locator(testId("joystick")).getAttribute("aria-disabled");
  result.joystick_z_aria_disabled = await page.locator(testId("joystick-z")).getAttribute("aria-disabled");
  result.controls_disabled = {};
  for (const id of ["deadman", "speed", "program-send", "program-start", "program-load-builtin", "program-builtin-select"]) {
    result.controls_disabled[id] = await disabled(id);
  }
  const reset = page.locator(testId("safety-reset"));
  result.reset_visible = await reset.isVisible();
  result.reset_disabled = await reset.isDisabled();
  result.calibration_panel_visible = await page.locator(testId("calibration-panel")).isVisible();
  result.estop_disabled = await disabled("estop");
  result.teleop_note = await text(page, "teleop-note");
  result.screenshot = await shot(page, "06-viewer");
  const problems = [];
  if (!result.read_only_note_visible) problems.push("the read-only note is not shown to a viewer");
  if (result.joystick_aria_disabled !== "true" || result.joystick_z_aria_disabled !== "true") problems.push("a joystick is enabled for a viewer");
  for (const [id, value] of Object.entries(result.controls_disabled)) {
    if (value !== true) problems.push(`control ${id} is not disabled for a viewer (${value})`);
  }
  if (result.reset_visible && !result.reset_disabled) problems.push("the safety reset is usable by a viewer");
  if (result.calibration_panel_visible) problems.push("the maintainer's calibration panel is shown to a viewer");
  if (result.estop_disabled !== false) problems.push("the e-stop is not enabled for a viewer");
  // Try to move anyway: nothing may be sent (the test checks the platform does not move).
  await holdDeadManKey(page);
  emit("deadman_down");
  const release = await dragJoystick(page, "joystick", 0.9, 0);
  emit("drag_start", { direction: [1, 0, 0] });
  await page.waitForTimeout(options.holdMs);
  result.twist_shown = await text(page, "teleop-twist");
  await page.keyboard.up("Space");
  await release();
  emit("drag_end");
  return problems;
}

const result = { step: options.step, url: options.url };
let problems = [];
const browser = await launchBrowser();
try {
  const page = await openHmi(browser);
  const run = { render: stepRender, joystick: stepJoystick, estop: stepEstop, "gcode-error": stepGcodeError, viewer: stepViewer, cause: stepCause }[options.step];
  problems = await run(page, result);
  result.hmi_errors = page.hmiErrors;
  result.messages = await text(page, "messages");
} catch (error) {
  problems.push(`browser step failed: ${String(error?.message ?? error).split("\n")[0]}`);
  try {
    const pages = browser.contexts().flatMap((c) => c.pages());
    if (pages.length > 0) {
      result.connection = await text(pages[0], "connection-state");
      result.connection_detail = await text(pages[0], "connection-detail");
      result.screenshot_failure = await shot(pages[0], `failed-${options.step}`);
    }
  } catch {
    // best effort only
  }
} finally {
  await browser.close();
}
result.problems = problems;
console.log(JSON.stringify({ result, ok: problems.length === 0 }));
process.exit(problems.length === 0 ? 0 : 1);
