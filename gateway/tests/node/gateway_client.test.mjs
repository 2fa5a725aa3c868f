// The Foxglove reference client (@foxglove/ws-protocol) against cdpr-gateway-test-server (the
// cdpr-gateway command line fed by the synthetic test source): subscribes to every advertised
// channel and decodes each with protobufjs from the advertised schema only. Also decodes the
// golden messages of tests/data/hmi with protobufjs and compares them with their manifest, and
// checks the Foxglove well-known channels (/tf, /cell/scene, /cell/pose_estimate) against the type
// definitions of @foxglove/schemas and against the snapshot they were derived from.
import { test, after, before } from "node:test";
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { createRequire } from "node:module";
import { tmpdir } from "node:os";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { randomBytes } from "node:crypto";

import WebSocket from "ws";

const require = createRequire(import.meta.url);
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const protobuf = require("protobufjs");
const descriptor = require("protobufjs/ext/descriptor");
const { foxgloveMessageSchemas } = require("@foxglove/schemas/internal");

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
    assert.deepEqual(topics, [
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
    const log = decoded.get("/log");
    assert.equal(log.name, "trajectory");
    assert.equal(log.level, "INFO");
    assert.match(log.message, /^plate [0-9]+ picked$/);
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

// The protobuf type a Foxglove field type maps to (as Foxglove's own .proto files spell them).
const PROTO_PRIMITIVES = {
  float64: ["double"],
  uint32: ["fixed32", "uint32"],
  uint8: ["bytes"],
  string: ["string"],
  boolean: ["bool"],
  bytes: ["bytes"],
};

// Every field of the @foxglove/schemas definition is in the advertised protobuf type with the
// same name, repetition and type (nested types checked recursively).
function assertMatchesFoxgloveSchema(type, schema, path = schema.name) {
  for (const field of schema.fields) {
    const protoField = type.fields[field.name];
    assert.ok(protoField, `${path}.${field.name} missing from the advertised ${type.fullName}`);
    protoField.resolve();
    assert.equal(protoField.repeated, Boolean(field.array), `${path}.${field.name}: repetition`);
    if (field.type.type === "primitive") {
      if (field.array && field.type.name === "uint8") continue; // bytes
      assert.ok(
        PROTO_PRIMITIVES[field.type.name]?.includes(protoField.type),
        `${path}.${field.name}: ${field.type.name} advertised as ${protoField.type}`,
      );
    } else if (field.type.type === "nested") {
      const nested = field.type.schema;
      const expected = nested.protoEquivalent ?? `foxglove.${nested.name}`;
      assert.equal(protoField.resolvedType.fullName.replace(/^\./, ""), expected, `${path}.${field.name}`);
      if (!nested.protoEquivalent) assertMatchesFoxgloveSchema(protoField.resolvedType, nested, `${path}.${field.name}`);
    } else if (field.type.type === "enum") {
      assert.ok(protoField.resolvedType?.values, `${path}.${field.name}: not an enum`);
      for (const value of field.type.enum.values) {
        assert.equal(protoField.resolvedType.values[value.name], value.value, `${path}.${field.name}: ${value.name}`);
      }
    }
  }
}

function stampOf(timestamp) {
  return (BigInt(timestamp.seconds ?? 0) * 1_000_000_000n + BigInt(timestamp.nanos ?? 0)).toString();
}

// The HMI's tension colours (hmi/src/model/tension.ts) as Foxglove colours (0..1).
function tensionRgb(tension, min, max) {
  let level = "ok";
  if (tension <= min || tension >= max) level = "limit";
  else if (tension < min + Math.abs(min) * 0.1 || tension > max - Math.abs(max) * 0.1) level = "near";
  const rgb = { ok: 0x2ecc71, near: 0xffb000, limit: 0xff3b30 }[level];
  return [(rgb >> 16) & 0xff, (rgb >> 8) & 0xff, rgb & 0xff].map((c) => c / 255);
}

test("/log: foxglove.Log with level, name, file:line, message and time", async () => {
  const client = connect(operatorToken);
  try {
    const channels = await withTimeout(new Promise((resolve) => client.on("advertise", resolve)), "advertise");
    const channel = channels.find((c) => c.topic === "/log");
    assert.ok(channel, "/log not advertised");
    assert.equal(channel.schemaName, "foxglove.Log");
    const type = rootFromDescriptorSet(Buffer.from(channel.schema, "base64")).lookupType(channel.schemaName);
    assertMatchesFoxgloveSchema(type, foxgloveMessageSchemas.Log);
    const subscription = client.subscribe(channel.id);
    const started = BigInt(Date.now()) * 1_000_000n;
    const line = await withTimeout(
      new Promise((resolve) => {
        client.on("message", ({ subscriptionId, data, timestamp }) => {
          if (subscriptionId !== subscription) return;
          const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
          resolve({ message: type.toObject(type.decode(bytes), { longs: String, enums: String }), logTime: timestamp });
        });
      }),
      "a /log message",
    );
    assert.equal(line.message.level, "INFO");
    assert.equal(line.message.name, "trajectory");
    assert.match(line.message.message, /^plate [0-9]+ picked$/);
    assert.equal(line.message.file, "trajectory_service.cpp");
    assert.equal(line.message.line, 123);
    const stamp = BigInt(stampOf(line.message.timestamp));
    assert.ok(stamp >= started - 1_000_000_000n, `log time ${stamp} before the test started`);
    assert.equal(line.logTime, stamp, "message log time = the line's time");
  } finally {
    client.close();
  }
});

test("Foxglove channels: SceneUpdate and FrameTransforms follow the snapshot, cable colours follow the tension", async () => {
  const client = connect(operatorToken);
  try {
    const channels = await withTimeout(new Promise((resolve) => client.on("advertise", resolve)), "advertise");
    const byTopic = new Map(channels.map((channel) => [channel.topic, channel]));
    const types = new Map();
    for (const [topic, schemaName] of [
      ["/tf", "FrameTransforms"],
      ["/cell/scene", "SceneUpdate"],
      ["/cell/pose_estimate", "PoseInFrame"],
      ["/cell/snapshot", null],
    ]) {
      const channel = byTopic.get(topic);
      assert.ok(channel, `${topic} not advertised`);
      const type = rootFromDescriptorSet(Buffer.from(channel.schema, "base64")).lookupType(channel.schemaName);
      if (schemaName) {
        assert.equal(channel.schemaName, `foxglove.${schemaName}`);
        assertMatchesFoxgloveSchema(type, foxgloveMessageSchemas[schemaName]);
      }
      types.set(client.subscribe(channel.id), { topic, type });
    }

    const snapshots = new Map(); // stamp_ns -> snapshot
    const transforms = [];
    const scenes = [];
    const poses = [];
    const cable8Colours = new Set();
    const staticEntities = new Set();
    await withTimeout(
      new Promise((resolve) => {
        client.on("message", ({ subscriptionId, data }) => {
          const { topic, type } = types.get(subscriptionId);
          const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
          const message = type.toObject(type.decode(bytes), { longs: String, enums: String, defaults: true });
          if (topic === "/cell/snapshot") snapshots.set(message.stamp_ns, message);
          else if (topic === "/tf") transforms.push(message);
          else if (topic === "/cell/pose_estimate") poses.push(message);
          else {
            scenes.push(message);
            for (const entity of message.entities) {
              if (["frame", "pulleys", "workspace", "path", "stands"].includes(entity.id)) staticEntities.add(entity.id);
              if (entity.id === "cables" && entity.lines.length === 8) {
                const c = entity.lines[7].color;
                cable8Colours.add([c.r, c.g, c.b].map((v) => v.toFixed(3)).join(","));
              }
            }
          }
          if (cable8Colours.size >= 2 && staticEntities.size === 5 && transforms.length >= 20) resolve();
        });
      }),
      "scene updates with both colours of cable 8",
    );

    // Every FrameTransforms: base -> platform is the snapshot's estimate of the same time stamp.
    let matched = 0;
    for (const message of transforms) {
      const platform = message.transforms.find((t) => t.child_frame_id === "platform");
      assert.ok(platform, "no base -> platform transform");
      assert.equal(platform.parent_frame_id, "base");
      const snapshot = snapshots.get(stampOf(platform.timestamp));
      if (!snapshot) continue; // received before the snapshot subscription took effect
      ++matched;
      const p = snapshot.pose_estimate;
      assert.deepEqual(platform.translation, { x: p.position.x, y: p.position.y, z: p.position.z });
      assert.deepEqual(platform.rotation, p.orientation);
      const setpoint = message.transforms.find((t) => t.child_frame_id === "platform_setpoint");
      assert.deepEqual(setpoint.translation, snapshot.pose_setpoint.position);
      const pulleys = message.transforms.filter((t) => t.child_frame_id.startsWith("pulley_"));
      assert.equal(pulleys.length, 8);
    }
    assert.ok(matched >= 10, `only ${matched} transforms matched a snapshot`);
    // The platform moves (the synthetic cell circles): the frame follows it.
    const xs = new Set(transforms.map((m) => m.transforms[0].translation.x));
    assert.ok(xs.size > 5, "the platform frame does not move");

    // Every SceneUpdate: eight cable lines from the tangent point A'_i to the anchor B_i of the
    // snapshot (the gateway's IGM II at the estimated pose), coloured by tension against the limits.
    let checkedScenes = 0;
    for (const message of scenes) {
      const cables = message.entities.find((e) => e.id === "cables");
      assert.ok(cables, "no cables entity");
      assert.equal(cables.frame_id, "base");
      const snapshot = snapshots.get(stampOf(cables.timestamp));
      if (!snapshot) continue;
      ++checkedScenes;
      assert.equal(cables.lines.length, 8);
      cables.lines.forEach((line, i) => {
        const cable = snapshot.cables[i];
        assert.equal(line.points.length, 2);
        assert.deepEqual(line.points[0], cable.tangent_point, `cable ${i + 1} start`);
        assert.deepEqual(line.points[1], cable.anchor_point, `cable ${i + 1} end`);
        const [r, g, b] = tensionRgb(cable.tension, cable.tension_min, cable.tension_max);
        assert.ok(Math.abs(line.color.r - r) < 1e-9 && Math.abs(line.color.g - g) < 1e-9 && Math.abs(line.color.b - b) < 1e-9,
          `cable ${i + 1} at ${cable.tension} N coloured ${JSON.stringify(line.color)}`);
      });
      const platform = message.entities.find((e) => e.id === "platform");
      assert.equal(platform.frame_id, "platform");
      assert.equal(platform.cubes.length, 1);
    }
    assert.ok(checkedScenes >= 10, `only ${checkedScenes} scenes matched a snapshot`);
    // Cable 8 passes its limit and back: red and green both seen.
    assert.ok(cable8Colours.has(tensionRgb(3100, 100, 3000).map((v) => v.toFixed(3)).join(",")));
    assert.ok(cable8Colours.has(tensionRgb(575, 100, 3000).map((v) => v.toFixed(3)).join(",")));
    assert.ok(poses.length > 0 && poses[0].frame_id === "base");
  } finally {
    client.close();
  }
});

// Every message path of the Foxglove layout (deploy/foxglove/cdpr-live.json) names an advertised
// topic and fields of its advertised schema.
test("the live Foxglove layout names advertised topics and fields", async () => {
  const here = dirname(fileURLToPath(import.meta.url));
  const layout = JSON.parse(readFileSync(join(here, "..", "..", "..", "deploy", "foxglove", "cdpr-live.json"), "utf8"));
  const client = connect(operatorToken);
  try {
    const channels = await withTimeout(new Promise((resolve) => client.on("advertise", resolve)), "advertise");
    const byTopic = new Map(channels.map((channel) => [channel.topic, channel]));
    const paths = [];
    for (const config of Object.values(layout.configById)) {
      for (const p of config.paths ?? []) paths.push(p.value);
      if (config.topicPath) paths.push(config.topicPath);
      if (config.topicToRender) paths.push(config.topicToRender);
      for (const topic of Object.keys(config.topics ?? {})) paths.push(topic);
    }
    assert.ok(paths.length >= 20);
    for (const path of paths) {
      const [, topic, rest] = /^(\/[^.]+)(.*)$/.exec(path);
      const channel = byTopic.get(topic);
      assert.ok(channel, `${path}: ${topic} is not advertised`);
      let type = rootFromDescriptorSet(Buffer.from(channel.schema, "base64")).lookupType(channel.schemaName);
      for (const part of rest.split(".").filter(Boolean)) {
        const name = part.replace(/\[\d+\]$/, "");
        const field = type.fields[name];
        assert.ok(field, `${path}: no field ${name} in ${type.fullName}`);
        field.resolve();
        assert.equal(field.repeated, part !== name, `${path}: ${name} repetition`);
        type = field.resolvedType;
      }
    }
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
