// ctest report_browser_charts: writes a synthetic recording (report_sample_writer), runs
// `cdpr report` on it, opens the HTML in headless Chromium (playwright-core, /usr/bin/chromium)
// offline, and checks that every chart rendered with data (an SVG path with >= 2 points per
// series, the tension limit lines, the stop events), that the interactive plots zoom on a drag,
// pan on shift + drag, read out the cursor's values and reset on a double-click, and that no
// request left the page. Saves a
// screenshot next to the report in $CDPR_REPORT_OUT_DIR. Exits 77 (skipped) without
// node_modules (`npm ci --prefix tests/report/node`) or without Chromium.
import { spawnSync } from "node:child_process";
import { existsSync, mkdirSync, statSync } from "node:fs";
import { createRequire } from "node:module";
import { dirname, join } from "node:path";
import { fileURLToPath, pathToFileURL } from "node:url";

const here = dirname(fileURLToPath(import.meta.url));
if (!existsSync(join(here, "node_modules", "playwright-core", "package.json"))) {
  console.log("SKIPPED: playwright-core missing; run 'npm ci --prefix tests/report/node' first");
  process.exit(77);
}
const chromium = process.env.CDPR_CHROMIUM ?? "/usr/bin/chromium";
if (!existsSync(chromium)) {
  console.log(`SKIPPED: no Chromium at ${chromium}`);
  process.exit(77);
}
const outDir = process.env.CDPR_REPORT_OUT_DIR;
const writer = process.env.CDPR_REPORT_SAMPLE_WRITER;
const cdpr = process.env.CDPR_EXECUTABLE;
if (!outDir || !writer || !cdpr) {
  console.error("CDPR_REPORT_OUT_DIR, CDPR_REPORT_SAMPLE_WRITER and CDPR_EXECUTABLE must be set (ctest sets them)");
  process.exit(1);
}
mkdirSync(outDir, { recursive: true });
const recording = join(outDir, "report_sample.mcap");
const report = join(outDir, "report_sample.html");
const screenshot = join(outDir, "report_sample.png");

function run(command, args) {
  const result = spawnSync(command, args, { encoding: "utf8", timeout: 60_000 });
  if (result.status !== 0) {
    console.error(`FAILED: ${command} ${args.join(" ")}\n${result.stdout}\n${result.stderr}`);
    process.exit(1);
  }
  return result.stdout;
}
run(writer, [recording]);
const summary = JSON.parse(run(cdpr, ["report", recording, "--out", report, "--max-points", "600", "--json"]));
const failures = [];
const check = (ok, what) => {
  if (!ok) failures.push(what);
};
check(summary.messages === 5000 * 4 + 500 + 3, `messages ${summary.messages}`);
check(summary.events === 3, `events ${summary.events}`);
check(statSync(report).size < 2_000_000, `report size ${statSync(report).size}`);

const require = createRequire(import.meta.url);
const { chromium: browserType } = require("playwright-core");
const browser = await browserType.launch({
  executablePath: chromium,
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"],
});
try {
  const page = await browser.newPage({ viewport: { width: 1000, height: 800 } });
  const external = [];
  page.on("request", (request) => {
    if (!request.url().startsWith("file:")) external.push(request.url());
  });
  const errors = [];
  page.on("pageerror", (error) => errors.push(String(error)));
  await page.goto(pathToFileURL(report).href);
  await page.waitForSelector("body[data-rendered=true]", { timeout: 15_000 });
  const charts = await page.$$eval("div.chart", (divs) =>
    divs.map((div) => ({
      id: div.dataset.chart,
      paths: [...div.querySelectorAll("path.series")].map((p) => ({
        points: Number(p.getAttribute("data-points")),
        segments: (p.getAttribute("d").match(/[ML]/g) ?? []).length,
        bad: /NaN|Infinity/.test(p.getAttribute("d")),
      })),
      limits: div.querySelectorAll("line.limit").length,
      events: div.querySelectorAll("circle.event").length,
      empty: div.querySelector(".empty") !== null,
    })),
  );
  const expected = {
    joint_errors: 8,
    tensions: 8,
    payload: 2,
    cartesian_error: 3,
    sml_alpha: 8,
    tda_area: 1,
    tda_lambda: 2,
    safety: 1,
  };
  check(charts.length === Object.keys(expected).length, `chart count ${charts.length}`);
  for (const [id, series] of Object.entries(expected)) {
    const chart = charts.find((c) => c.id === id);
    if (!chart) {
      failures.push(`chart ${id} missing`);
      continue;
    }
    check(!chart.empty, `chart ${id} has no data`);
    check(chart.paths.length === series, `chart ${id}: ${chart.paths.length} series, expected ${series}`);
    for (const p of chart.paths) {
      check(p.points >= 2 && p.segments === p.points, `chart ${id}: path with ${p.points} points / ${p.segments} segments`);
      check(p.points <= 600, `chart ${id}: ${p.points} points above --max-points 600`);
      check(!p.bad, `chart ${id}: NaN in a path`);
    }
  }
  check(charts.find((c) => c.id === "tensions")?.limits === 3, "tension chart without its 3 limit lines");
  check(charts.find((c) => c.id === "safety")?.events === 3, "safety chart without its 3 event markers");
  // Interactive plots (uPlot): a drag on a chart zooms it, shift + drag pans it, the legend reads
  // the values under the cursor, double-click resets.
  const range = (id) => page.evaluate((chartId) => {
    const x = window.cdprCharts[chartId].scales.x;
    return [x.min, x.max];
  }, id);
  const over = await page.$('div.chart[data-chart="tensions"] .u-over');
  check(over !== null, "tension chart has no interactive plot");
  if (over) {
    await over.scrollIntoViewIfNeeded();
    const box = await over.boundingBox();
    const full = await range("tensions");
    await page.mouse.move(box.x + box.width * 0.3, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.45, box.y + box.height / 2, { steps: 5 });
    await page.mouse.move(box.x + box.width * 0.6, box.y + box.height / 2, { steps: 5 });
    await page.mouse.up();
    const zoomed = await range("tensions");
    const span = (r) => r[1] - r[0];
    check(span(zoomed) < 0.5 * span(full) && zoomed[0] > full[0] && zoomed[1] < full[1],
      `drag did not zoom: ${JSON.stringify(full)} -> ${JSON.stringify(zoomed)}`);
    await page.keyboard.down("Shift");
    await page.mouse.move(box.x + box.width * 0.6, box.y + box.height / 2);
    await page.mouse.down();
    await page.mouse.move(box.x + box.width * 0.4, box.y + box.height / 2, { steps: 5 });
    await page.mouse.up();
    await page.keyboard.up("Shift");
    const panned = await range("tensions");
    check(Math.abs(span(panned) - span(zoomed)) < 1e-6 * span(full) && panned[0] > zoomed[0],
      `shift + drag did not pan: ${JSON.stringify(zoomed)} -> ${JSON.stringify(panned)}`);
    await page.mouse.move(box.x + box.width * 0.5, box.y + box.height / 2);
    const readout = await page.$$eval('div.chart[data-chart="tensions"] .u-legend .u-value', (cells) =>
      cells.map((c) => c.textContent));
    check(readout.length >= 9 && readout.slice(0, 9).every((v) => v !== "-" && !Number.isNaN(Number(v))),
      `cursor readout ${JSON.stringify(readout)}`);
    await page.mouse.dblclick(box.x + box.width * 0.5, box.y + box.height / 2);
    const reset = await range("tensions");
    check(Math.abs(span(reset) - span(full)) < 1e-6 * span(full), `double-click did not reset: ${JSON.stringify(reset)}`);
  }
  const interactive = await page.$$eval("div.chart .u-over", (els) => els.length);
  check(interactive === Object.keys(expected).length, `${interactive} interactive plots`);
  const rows = await page.$$eval("#events tr", (trs) => trs.length - 1);
  check(rows === 3, `events table has ${rows} rows`);
  check(external.length === 0, `requests outside the file: ${external.join(", ")}`);
  check(errors.length === 0, `page errors: ${errors.join("; ")}`);
  await page.screenshot({ path: screenshot, fullPage: true });
  console.log(`screenshot: ${screenshot}`);
} finally {
  await browser.close();
}
if (failures.length > 0) {
  console.error("FAILED:\n  " + failures.join("\n  "));
  process.exit(1);
}
console.log(`OK: ${report}`);
