#!/usr/bin/env node
// gateway_browser_tls: the HMI in Debian Chromium over HTTPS/WSS (cdpr-gateway-test-server with the
// certificate of deploy/security/make-certs.sh; Chromium trusts exactly that certificate through
// its public-key hash, --ignore-certificate-errors-spki-list, nothing else is ignored):
//   1. https://127.0.0.1:PORT/?token=... loads, connects; afterwards location.href has no token
//      and the HMI shows the token's role (the WebSocket works on the session cookie);
//   2. a reload (no token anywhere) connects again on the session;
//   3. a page of another origin (https://127.0.0.1:OTHER/, same site: the cookie goes along)
//      cannot open the gateway's WebSocket (the gateway answers 403 to its Origin) nor log in.
// Usage: browser_tls_test.mjs GATEWAY_TEST_SERVER MAKE_CERTS HMI_DIST
// Exit 0 pass, 1 fail, 77 skip (a SKIP: line says why).
import { spawn, spawnSync } from "node:child_process";
import { createHash, randomBytes, X509Certificate } from "node:crypto";
import { existsSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import https from "node:https";
import { tmpdir } from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
const [serverPath, makeCerts, hmiDist] = process.argv.slice(2);
const skip = (why) => {
  console.log(`SKIP: ${why}`);
  process.exit(77);
};
if (!serverPath || !makeCerts || !hmiDist) {
  console.error("usage: browser_tls_test.mjs GATEWAY_TEST_SERVER MAKE_CERTS HMI_DIST");
  process.exit(2);
}
const hmiModules = path.join(here, "..", "..", "hmi", "node_modules", "playwright-core");
if (!existsSync(hmiModules)) skip("hmi/node_modules (playwright-core) missing: run npm ci in hmi/");
if (!existsSync(path.join(hmiDist, "index.html"))) skip(`the HMI is not built (${hmiDist}/index.html; target hmi)`);
const chromiumPath = process.env.CDPR_CHROMIUM ?? "/usr/bin/chromium";
if (!existsSync(chromiumPath)) skip(`${chromiumPath} missing (Debian package chromium)`);
const { launchBrowser, newHmiPage, waitForConnected } = await import(path.join(here, "..", "..", "hmi", "tests", "browser.mjs"));

const TIMEOUT_MS = 60_000;
const failures = [];
const check = (condition, what) => {
  console.log(`${condition ? "ok" : "FAIL"}: ${what}`);
  if (!condition) failures.push(what);
};

const work = mkdtempSync(path.join(tmpdir(), "cdpr-gateway-browser-"));
const children = [];
let browser;
let foreign;
const cleanup = async () => {
  await browser?.close().catch(() => {});
  foreign?.close();
  for (const child of children) child.kill("SIGTERM");
  rmSync(work, { recursive: true, force: true });
};

try {
  const certs = path.join(work, "certs");
  const made = spawnSync("bash", [makeCerts, "--gateway-tls-only", certs], {
    env: { ...process.env, CDPR_GATEWAY_TLS_NAMES: "127.0.0.1 localhost" },
    encoding: "utf8",
  });
  if (made.status !== 0) throw new Error(`make-certs.sh failed: ${made.stderr}`);
  const certFile = path.join(certs, "gateway-tls", "cert.pem");
  const keyFile = path.join(certs, "gateway-tls", "key.pem");
  const spki = new X509Certificate(readFileSync(certFile)).publicKey.export({ type: "spki", format: "der" });
  const spkiHash = createHash("sha256").update(spki).digest("base64");

  const token = `t-${randomBytes(16).toString("hex")}`;
  writeFileSync(path.join(work, "tokens"), `operator olga ${token}\n`, { mode: 0o600 });
  const gateway = spawn(serverPath, ["--bind", "127.0.0.1", "--port", "0", "--tokens", path.join(work, "tokens"),
    "--hmi-dir", hmiDist, "--tls-cert", certFile, "--tls-key", keyFile], { stdio: ["ignore", "pipe", "pipe"] });
  children.push(gateway);
  let gatewayLog = "";
  const port = await new Promise((resolve, reject) => {
    const timer = setTimeout(() => reject(new Error(`gateway did not start: ${gatewayLog}`)), 15_000);
    const onData = (chunk) => {
      gatewayLog += chunk.toString();
      const match = /listening on https:\/\/127\.0\.0\.1:(\d+)/.exec(gatewayLog);
      if (match) {
        clearTimeout(timer);
        resolve(Number(match[1]));
      }
    };
    gateway.stdout.on("data", onData);
    gateway.stderr.on("data", onData);
    gateway.on("exit", (code) => reject(new Error(`gateway exited with ${code}: ${gatewayLog}`)));
  });
  const origin = `https://127.0.0.1:${port}`;

  // The other origin: a page on another port of the same host (same site) trying the gateway.
  const foreignPage = `<!doctype html><title>foreign</title><script>
    window.attempt = new Promise((resolve) => {
      const ws = new WebSocket("wss://127.0.0.1:${port}/", ["foxglove.websocket.v1"]);
      ws.onopen = () => resolve("open");
      ws.onerror = () => resolve("error");
      ws.onclose = (event) => resolve("closed " + event.code);
    });
    window.login = fetch("https://127.0.0.1:${port}/api/session", { method: "POST", credentials: "include",
      headers: { Authorization: "Bearer ${token}" } }).then((r) => "HTTP " + r.status, (e) => "blocked: " + e.message);
  </script>`;
  foreign = https.createServer({ cert: readFileSync(certFile), key: readFileSync(keyFile) }, (_request, response) => {
    response.writeHead(200, { "Content-Type": "text/html" });
    response.end(foreignPage);
  });
  const foreignPort = await new Promise((resolve) => foreign.listen(0, "127.0.0.1", () => resolve(foreign.address().port)));

  browser = await launchBrowser({ args: [`--ignore-certificate-errors-spki-list=${spkiHash}`] });
  const page = await newHmiPage(browser, { width: 1280, height: 800 });
  await page.goto(`${origin}/?token=${token}`, { waitUntil: "load", timeout: TIMEOUT_MS });
  await waitForConnected(page, TIMEOUT_MS);
  const href = await page.evaluate(() => location.href);
  check(!href.includes("token") && !href.includes(token), `after login location.href has no token (${href})`);
  await page.waitForFunction(() => /operator/i.test(document.querySelector('[data-testid="role"]')?.textContent ?? ""),
    null, { timeout: TIMEOUT_MS });
  check(true, "the WebSocket works on the session: the HMI shows the operator role");
  const cookies = await page.context().cookies(origin);
  const session = cookies.find((cookie) => cookie.name === "cdpr_session");
  check(session?.httpOnly === true && session?.secure === true && session?.sameSite === "Strict",
    `session cookie HttpOnly, Secure, SameSite=Strict (${JSON.stringify(session && { ...session, value: "***" })})`);
  check(session && session.value !== token, "the cookie is not the token");
  const visible = await page.evaluate(() => document.cookie);
  check(!visible.includes("cdpr_session"), "the page's scripts cannot read the session cookie");

  await page.reload({ waitUntil: "load", timeout: TIMEOUT_MS });
  await waitForConnected(page, TIMEOUT_MS);
  await page.waitForFunction(() => /operator/i.test(document.querySelector('[data-testid="role"]')?.textContent ?? ""),
    null, { timeout: TIMEOUT_MS });
  check(!(await page.evaluate(() => location.href)).includes("token"), "a reload connects again on the session, no token");

  const other = await page.context().newPage();
  await other.goto(`https://127.0.0.1:${foreignPort}/`, { waitUntil: "load", timeout: TIMEOUT_MS });
  const attempt = await other.evaluate(() => window.attempt);
  check(attempt !== "open", `a page of https://127.0.0.1:${foreignPort} cannot open the socket (${attempt})`);
  const login = await other.evaluate(() => window.login);
  check(!login.startsWith("HTTP 2"), `nor log in (${login})`);
  await new Promise((resolve) => setTimeout(resolve, 200));
  check(gatewayLog.includes(`WebSocket upgrade refused (403): origin 'https://127.0.0.1:${foreignPort}' not allowed`),
    "the gateway refused its upgrade with 403 for the origin");
  // The synthetic cell names an onboard camera stream on 127.0.0.1:8081 that nobody serves here.
  const errors = page.hmiErrors.filter((e) => !/favicon|ERR_CONNECTION_REFUSED/.test(e));
  check(errors.length === 0, `no page errors (${errors.join("; ")})`);
} catch (error) {
  failures.push(String(error?.stack ?? error));
  console.log(`FAIL: ${error?.stack ?? error}`);
} finally {
  await cleanup();
}
console.log(failures.length === 0 ? "PASS" : `FAILED: ${failures.length}`);
process.exit(failures.length === 0 ? 0 : 1);
