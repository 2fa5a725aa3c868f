// HTTPS / WSS of cdpr-gateway-test-server with the certificates of deploy/security/make-certs.sh:
// the Foxglove reference client over WSS trusting only the test CA decodes every channel; a client
// that trusts another CA refuses the server, plain WebSocket to the TLS port gets no upgrade, the
// login cookie is Secure; with --tls-client-ca a client without a certificate (or with one of
// another CA) is refused and the panel PC's certificate is served.
import { test, after, before } from "node:test";
import assert from "node:assert/strict";
import { spawn, spawnSync } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { randomBytes } from "node:crypto";
import https from "node:https";

import WebSocket from "ws";

const require = createRequire(import.meta.url);
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const protobuf = require("protobufjs");
const descriptor = require("protobufjs/ext/descriptor");

const here = dirname(fileURLToPath(import.meta.url));
const MAKE_CERTS = join(here, "..", "..", "..", "deploy", "security", "make-certs.sh");
const STEP_TIMEOUT_MS = 10_000;

function withTimeout(promise, what, ms = STEP_TIMEOUT_MS) {
  let timer;
  const timeout = new Promise((_, reject) => {
    timer = setTimeout(() => reject(new Error(`timed out after ${ms} ms: ${what}`)), ms);
  });
  return Promise.race([promise, timeout]).finally(() => clearTimeout(timer));
}

let directory;
let certs; // the test CA and its certificates
let otherCerts; // another CA (not trusted by anybody here)
const servers = [];
const operatorToken = `t-${randomBytes(16).toString("hex")}`;

function makeCerts(out) {
  const result = spawnSync("bash", [MAKE_CERTS, "--gateway-tls-only", out], {
    env: { ...process.env, CDPR_GATEWAY_TLS_NAMES: "localhost 127.0.0.1", CDPR_GATEWAY_TLS_CLIENTS: "panel" },
    encoding: "utf8",
  });
  assert.equal(result.status, 0, `make-certs.sh failed: ${result.stderr}`);
  const read = (path) => readFileSync(join(out, path));
  return {
    ca: read("tls_ca.pem"),
    cert: join(out, "gateway-tls", "cert.pem"),
    key: join(out, "gateway-tls", "key.pem"),
    caFile: join(out, "tls_ca.pem"),
    clientCert: read("gateway-tls/clients/panel/cert.pem"),
    clientKey: read("gateway-tls/clients/panel/key.pem"),
  };
}

async function startGateway(extraArgs) {
  const tokens = join(directory, "tokens");
  const server = spawn(
    process.env.CDPR_GATEWAY_TEST_SERVER,
    ["--bind", "127.0.0.1", "--port", "0", "--tokens", tokens, ...extraArgs],
    { stdio: ["ignore", "pipe", "pipe"] },
  );
  servers.push(server);
  const port = await withTimeout(
    new Promise((resolve, reject) => {
      let output = "";
      const onData = (chunk) => {
        output += chunk.toString();
        const match = /listening on https:\/\/127\.0\.0\.1:(\d+)/.exec(output);
        if (match) resolve(Number(match[1]));
      };
      server.stdout.on("data", onData);
      server.stderr.on("data", onData);
      server.on("exit", (code) => reject(new Error(`gateway exited with ${code}: ${output}`)));
    }),
    "gateway start",
  );
  return port;
}

// Resolves "open" or rejects with the error / close of a WebSocket.
function opens(ws) {
  return withTimeout(
    new Promise((resolve, reject) => {
      ws.on("open", () => resolve("open"));
      ws.on("error", (error) => reject(error));
      ws.on("unexpected-response", (_request, response) => reject(new Error(`HTTP ${response.statusCode}`)));
      ws.on("close", (code) => reject(new Error(`closed ${code}`)));
    }),
    "WebSocket open",
  );
}

let port; // TLS gateway without client certificates

before(async () => {
  directory = mkdtempSync(join(tmpdir(), "cdpr-gateway-tls-"));
  writeFileSync(join(directory, "tokens"), `operator olga ${operatorToken}\n`, { mode: 0o600 });
  certs = makeCerts(join(directory, "certs"));
  otherCerts = makeCerts(join(directory, "other-certs"));
  port = await startGateway(["--tls-cert", certs.cert, "--tls-key", certs.key]);
});

after(() => {
  for (const server of servers) server.kill("SIGTERM");
  if (directory) rmSync(directory, { recursive: true, force: true });
});

test("FoxgloveClient over WSS with the test CA decodes every channel", async () => {
  const ws = new WebSocket(`wss://127.0.0.1:${port}/`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL], {
    ca: certs.ca,
    headers: { Authorization: `Bearer ${operatorToken}` },
  });
  const client = new FoxgloveClient({ ws });
  try {
    const channels = await withTimeout(new Promise((resolve) => client.on("advertise", resolve)), "advertise");
    assert.ok(ws._socket.getProtocol() === "TLSv1.3" || ws._socket.getProtocol() === "TLSv1.2", ws._socket.getProtocol());
    const typeBySubscription = new Map();
    const topicBySubscription = new Map();
    for (const channel of channels) {
      const root = protobuf.Root.fromDescriptor(descriptor.FileDescriptorSet.decode(Buffer.from(channel.schema, "base64")));
      const subscriptionId = client.subscribe(channel.id);
      typeBySubscription.set(subscriptionId, root.lookupType(channel.schemaName));
      topicBySubscription.set(subscriptionId, channel.topic);
    }
    const decoded = new Map();
    await withTimeout(
      new Promise((resolve) => {
        client.on("message", ({ subscriptionId, data }) => {
          const type = typeBySubscription.get(subscriptionId);
          const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
          decoded.set(topicBySubscription.get(subscriptionId), type.toObject(type.decode(bytes), { enums: String }));
          if (decoded.size === channels.length) resolve();
        });
      }),
      "a message on every channel over WSS",
    );
    assert.deepEqual([...decoded.keys()].sort(), [
      "/cell/geometry",
      "/cell/motion",
      "/cell/parts",
      "/cell/pose_estimate",
      "/cell/pose_setpoint",
      "/cell/program",
      "/cell/safety",
      "/cell/scene",
      "/cell/snapshot",
      "/gateway/session",
      "/log",
      "/tf",
    ]);
    assert.equal(decoded.get("/cell/snapshot").cables.length, 8);
    assert.equal(decoded.get("/cell/geometry").cell_name, "romp");
    assert.equal(decoded.get("/gateway/session").user_name, "olga");
  } finally {
    client.close();
  }
});

test("TLS 1.2 is served (the floor), and the login cookie over HTTPS is Secure", async () => {
  const reply = await withTimeout(
    new Promise((resolve, reject) => {
      const request = https.request(
        { host: "127.0.0.1", port, path: "/api/session", method: "POST", ca: certs.ca, maxVersion: "TLSv1.2",
          headers: { Authorization: `Bearer ${operatorToken}` } },
        (response) => {
          response.resume();
          resolve({ status: response.statusCode, cookie: response.headers["set-cookie"]?.[0] ?? "",
                    protocol: response.socket.getProtocol() });
        },
      );
      request.on("error", reject);
      request.end();
    }),
    "HTTPS login",
  );
  assert.equal(reply.status, 200);
  assert.equal(reply.protocol, "TLSv1.2");
  assert.match(reply.cookie, /^cdpr_session=[0-9a-f]{64}; Path=\/; HttpOnly; SameSite=Strict; Max-Age=\d+; Secure$/);
});

test("a client trusting another CA refuses the gateway's certificate", async () => {
  const ws = new WebSocket(`wss://127.0.0.1:${port}/?token=${operatorToken}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL], {
    ca: otherCerts.ca,
  });
  await assert.rejects(opens(ws), (error) => {
    assert.match(String(error.code ?? error.message), /UNABLE_TO_VERIFY|SELF_SIGNED|CERT/);
    return true;
  });
});

test("plain WebSocket to the TLS port gets no upgrade", async () => {
  const ws = new WebSocket(`ws://127.0.0.1:${port}/?token=${operatorToken}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  await assert.rejects(opens(ws));
});

test("--tls-client-ca: without a client certificate refused, with the panel's served, another CA's refused", async () => {
  const mutualPort = await startGateway(["--tls-cert", certs.cert, "--tls-key", certs.key, "--tls-client-ca", certs.caFile]);
  const url = `wss://127.0.0.1:${mutualPort}/?token=${operatorToken}`;
  const protocols = [FoxgloveClient.SUPPORTED_SUBPROTOCOL];
  await assert.rejects(opens(new WebSocket(url, protocols, { ca: certs.ca })), "no client certificate");
  await assert.rejects(
    opens(new WebSocket(url, protocols, { ca: certs.ca, cert: otherCerts.clientCert, key: otherCerts.clientKey })),
    "a client certificate of another CA",
  );
  const ws = new WebSocket(url, protocols, { ca: certs.ca, cert: certs.clientCert, key: certs.clientKey });
  assert.equal(await opens(ws), "open");
  ws.close();
});
