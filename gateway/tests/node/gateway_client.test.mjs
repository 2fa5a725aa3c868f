// The Foxglove reference client (@foxglove/ws-protocol) against cdpr-gateway-test-server (the
// cdpr-gateway command line fed by the synthetic test source): subscribes to every advertised
// channel and decodes each with protobufjs from the advertised schema only. Also decodes the
// golden messages of tests/data/hmi with protobufjs and compares them with their manifest.
import { test, after, before } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { randomBytes } from "node:crypto";

import WebSocket from "ws";

const require = createRequire(import.meta.url);
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const protobuf = require("protobufjs");
const descriptor = require("protobufjs/ext/descriptor");

const STEP_TIMEOUT_MS = 10_000;

// protobufjs keeps the proto field names (snake_case) when it loads a descriptor set; the proto3
// JSON mapping of the manifest uses lowerCamelCase.
function camelCaseKeys(value) {
  if (Array.isArray(value)) {
    return value.map(camelCaseKeys);
  }
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(
      Object.entries(value).map(([key, inner]) => [
        key.replace(/_([a-z0-9])/g, (_, letter) => letter.toUpperCase()),
        camelCaseKeys(inner),
      ]),
    );
  }
  return value;
}

function rootFromDescriptorSet(bytes) {
  return protobuf.Root.fromDescriptor(descriptor.FileDescriptorSet.decode(bytes));
}

function withTimeout(promise, what, ms = STEP_TIMEOUT_MS) {
  let timer;
  const timeout = new Promise((_, reject) => {
    timer = setTimeout(() => reject(new Error(`timed out after ${ms} ms: ${what}`)), ms);
  });
  return Promise.race([promise, timeout]).finally(() => clearTimeout(timer));
}

let server;
let directory;
let port;
const operatorToken = `t-${randomBytes(16).toString("hex")}`;

before(async () => {
  directory = mkdtempSync(join(tmpdir(), "cdpr-gateway-node-"));
  const tokens = join(directory, "tokens");
  writeFileSync(tokens, `operator olga ${operatorToken}\n`, { mode: 0o600 });
  server = spawn(process.env.CDPR_GATEWAY_TEST_SERVER, ["--bind", "127.0.0.1", "--port", "0", "--tokens", tokens], {
    stdio: ["ignore", "pipe", "pipe"],
  });
  port = await withTimeout(
    new Promise((resolve, reject) => {
      let output = "";
      const onData = (chunk) => {
        output += chunk.toString();
        const match = /listening on http:\/\/127\.0\.0\.1:(\d+)/.exec(output);
        if (match) {
          resolve(Number(match[1]));
        }
      };
      server.stdout.on("data", onData);
      server.stderr.on("data", onData);
      server.on("exit", (code) => reject(new Error(`gateway exited with ${code}: ${output}`)));
    }),
    "gateway start",
  );
});

after(() => {
  server?.kill("SIGTERM");
  if (directory) {
    rmSync(directory, { recursive: true, force: true });
  }
});

function connect(token) {
  const ws = new WebSocket(`ws://127.0.0.1:${port}/?token=${token}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]);
  return new FoxgloveClient({ ws });
}

test("FoxgloveClient subscribes to every advertised channel and decodes it from the advertised schema", async () => {
  const client = connect(operatorToken);
  try {
    const serverInfo = withTimeout(new Promise((resolve) => client.on("serverInfo", resolve)), "serverInfo");
    const channels = await withTimeout(new Promise((resolve) => client.on("advertise", resolve)), "advertise");
    const info = await serverInfo;
    assert.equal(info.name, "cdpr-gateway");
    assert.deepEqual(info.capabilities, ["clientPublish"]);

    const topics = channels.map((channel) => channel.topic).sort();
    assert.deepEqual(topics, ["/cell/geometry", "/cell/parts", "/cell/program", "/cell/snapshot", "/gateway/session"]);

    const typeBySubscription = new Map();
    const topicBySubscription = new Map();
    for (const channel of channels) {
      assert.equal(channel.encoding, "protobuf");
      const root = rootFromDescriptorSet(Buffer.from(channel.schema, "base64"));
      const type = root.lookupType(channel.schemaName);
      const subscriptionId = client.subscribe(channel.id);
      typeBySubscription.set(subscriptionId, type);
      topicBySubscription.set(subscriptionId, channel.topic);
    }

    const decoded = new Map();
    await withTimeout(
      new Promise((resolve) => {
        client.on("message", ({ subscriptionId, data }) => {
          const type = typeBySubscription.get(subscriptionId);
          assert.ok(type, `message for unknown subscription ${subscriptionId}`);
          const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
          const message = type.toObject(type.decode(bytes), { longs: String, enums: String });
          decoded.set(topicBySubscription.get(subscriptionId), message);
          if (decoded.size === channels.length) {
            resolve();
          }
        });
      }),
      "a message on every channel",
    );

    const snapshot = decoded.get("/cell/snapshot");
    assert.equal(snapshot.cables.length, 8);
    assert.equal(snapshot.safety.state, "SAFETY_STATE_OPERATIONAL");
    const geometry = decoded.get("/cell/geometry");
    assert.equal(geometry.cables.length, 8);
    assert.equal(geometry.cell_name, "romp");
    assert.equal(decoded.get("/cell/program").name, "pick_and_place");
    assert.equal(decoded.get("/cell/parts").kind, "PART_EVENT_PICKED");
    const session = decoded.get("/gateway/session");
    assert.equal(session.role, "ROLE_OPERATOR");
    assert.equal(session.user_name, "olga");
  } finally {
    client.close();
  }
});

test("teleop published through clientAdvertise takes the lease, visible on /gateway/session", async () => {
  const client = connect(operatorToken);
  try {
    const channels = await withTimeout(new Promise((resolve) => client.on("advertise", resolve)), "advertise");
    const sessionChannel = channels.find((channel) => channel.topic === "/gateway/session");
    const root = rootFromDescriptorSet(Buffer.from(sessionChannel.schema, "base64"));
    const SessionState = root.lookupType("cdpr.hmi.SessionState");
    const TeleopInput = root.lookupType("cdpr.hmi.TeleopInput");
    const statuses = [];
    client.on("status", (status) => statuses.push(status));

    const teleopChannel = client.advertise({
      topic: "/operator/teleop",
      encoding: "protobuf",
      schemaName: "cdpr.hmi.TeleopInput",
    });
    const sessionSubscription = client.subscribe(sessionChannel.id);
    const leaseHeld = withTimeout(
      new Promise((resolve) => {
        client.on("message", ({ subscriptionId, data }) => {
          if (subscriptionId !== sessionSubscription) {
            return;
          }
          const state = SessionState.decode(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
          if (state.lease_held_by_you) {
            resolve(state);
          }
        });
      }),
      "lease held by this client",
    );
    const input = TeleopInput.encode({ twist: [0.1, 0, 0, 0, 0, 0], dead_man: true, seq: 1 }).finish();
    client.sendMessage(teleopChannel, input);
    const state = await leaseHeld;
    assert.equal(state.lease_holder, "olga");
    assert.deepEqual(statuses, []);
  } finally {
    client.close();
  }
});

test("golden messages decode with protobufjs to their manifest expectation", () => {
  const goldenDir = process.env.CDPR_GOLDEN_DIR;
  assert.ok(goldenDir, "CDPR_GOLDEN_DIR is not set");
  const manifest = JSON.parse(readFileSync(join(goldenDir, "manifest.json"), "utf8"));
  const root = rootFromDescriptorSet(readFileSync(join(goldenDir, manifest.descriptorSet)));
  assert.equal(manifest.messages.length, 11);
  for (const entry of manifest.messages) {
    const type = root.lookupType(entry.schemaName);
    const message = type.decode(readFileSync(join(goldenDir, entry.file)));
    // toJSON: the proto3 JSON mapping (lowerCamelCase, enums by name, 64-bit integers as strings).
    assert.deepEqual(camelCaseKeys(message.toJSON()), entry.expected, entry.name);
  }
});
