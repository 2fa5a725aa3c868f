// The shared golden Protobuf messages (tests/data/hmi, written by the gateway's golden generator)
// decoded with the HMI's decoding path: the descriptor set as the gateway advertises it (base64),
// protobufjs reflection, and the plain objects the views read. Client messages are also encoded
// by the HMI and compared byte for byte.
import { readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

import { describe, expect, test } from "vitest";

import { SchemaCache, decodeMessage, encodeMessage, rootFromDescriptorSet } from "../src/connection/schema";
import type { CellGeometry, CellSnapshot, PartEvent, ProgramText, SessionState } from "../src/model/messages";
import { CLIENT_TOPICS, SERVER_TOPICS } from "../src/model/messages";
import { makeTeleopInput } from "../src/model/teleop";

const GOLDEN_DIR = process.env.CDPR_GOLDEN_DIR ?? join(dirname(fileURLToPath(import.meta.url)), "..", "..", "tests", "data", "hmi");

interface ManifestEntry {
  name: string;
  file: string;
  schemaName: string;
  topic: string;
  size: number;
  expected: unknown;
}
const manifest = JSON.parse(readFileSync(join(GOLDEN_DIR, "manifest.json"), "utf8")) as { descriptorSet: string; messages: ManifestEntry[] };
const descriptorBytes = readFileSync(join(GOLDEN_DIR, manifest.descriptorSet));
const schemaBase64 = Buffer.from(descriptorBytes).toString("base64");
const schemas = new SchemaCache();

function golden(name: string): { entry: ManifestEntry; bytes: Uint8Array } {
  const entry = manifest.messages.find((m) => m.name === name);
  if (!entry) throw new Error(`golden message ${name} missing from the manifest`);
  return { entry, bytes: new Uint8Array(readFileSync(join(GOLDEN_DIR, entry.file))) };
}

function decode<T>(name: string): T {
  const { entry, bytes } = golden(name);
  return decodeMessage<T>(schemas.type(schemaBase64, entry.schemaName), bytes);
}

function camelCaseKeys(value: unknown): unknown {
  if (Array.isArray(value)) return value.map(camelCaseKeys);
  if (value !== null && typeof value === "object") {
    return Object.fromEntries(
      Object.entries(value).map(([key, inner]) => [key.replace(/_([a-z0-9])/g, (_m, c: string) => c.toUpperCase()), camelCaseKeys(inner)]),
    );
  }
  return value;
}

describe("golden messages", () => {
  test("the manifest lists every channel of hmi.proto", () => {
    const topics = new Set(manifest.messages.map((m) => m.topic));
    for (const topic of Object.values(SERVER_TOPICS)) expect(topics).toContain(topic);
    for (const { topic } of Object.values(CLIENT_TOPICS)) expect(topics).toContain(topic);
    for (const m of manifest.messages) {
      const client = Object.values(CLIENT_TOPICS).find((c) => c.topic === m.topic);
      if (client) expect(m.schemaName).toBe(client.schemaName);
    }
  });

  test.each(manifest.messages.map((m) => [m.name, m] as const))("%s decodes to its proto3 JSON expectation", (_name, entry) => {
    const root = rootFromDescriptorSet(descriptorBytes);
    const type = root.lookupType(entry.schemaName);
    const bytes = new Uint8Array(readFileSync(join(GOLDEN_DIR, entry.file)));
    expect(bytes.length).toBe(entry.size);
    const object = type.toObject(type.decode(bytes), { longs: String, enums: String });
    expect(camelCaseKeys(object)).toEqual(entry.expected);
  });

  test("snapshot: cables, magnets, plates, payload, safety, motion", () => {
    const s = decode<CellSnapshot>("cell_snapshot");
    expect(s.cycle).toBe(0);
    expect(s.stamp_ns).toBeCloseTo(1.7e18, -6);
    expect(s.simulated).toBe(true);
    expect(s.cables).toHaveLength(8);
    expect(s.cables[0].tension).toBe(400);
    expect(s.cables[7].tension).toBe(575);
    expect(s.cables[0].tension_min).toBe(100);
    expect(s.cables[0].tension_max).toBe(3000);
    expect(s.cables[0].tension_measured).toBe(true);
    expect(s.cables[0].direction!.x).toBeCloseTo(0.7624928516630234, 12);
    expect(s.magnets).toHaveLength(4);
    expect(s.magnets[0]).toEqual({ index: 0, on: true, plate_attached: true, plate_id: 7, plate_category: "steel-600x400" });
    expect(s.magnets[1]).toEqual({ index: 1, on: false, plate_attached: false, plate_id: 0, plate_category: "" });
    expect(s.plates.map((p) => p.id)).toEqual([7, 8, 9]);
    expect(s.plates[0].attached).toBe(true);
    expect(s.plates[1].category).toBe("aluminium-400x300");
    expect(s.plates[0].size).toEqual({ x: 0.6, y: 0.4, z: 0.01 });
    expect(s.payload!.mass).toBe(18.6);
    expect(s.payload!.valid).toBe(true);
    expect(s.payload!.centre_of_mass).toEqual({ x: 0.01, y: -0.02, z: -0.15 });
    expect(s.safety!.state).toBe("SAFETY_STATE_OPERATIONAL");
    expect(s.safety!.stop_category).toBe("STOP_CATEGORY_NONE");
    expect(s.safety!.causes).toEqual([]);
    expect(s.safety!.seq).toBe(42);
    expect(s.motion!.state).toBe("MOTION_STATE_RUNNING");
    expect(s.motion!.running_line).toBe(12);
    expect(s.motion!.program_name).toBe("pick_and_place");
    expect(s.motion!.error).toBeNull();
    expect(s.motion!.work_offset).toEqual({ code: "G56", work_piece: "stand 2", origin: { x: 0.3, y: 1.4, z: 0.5 }, rotation: 0 });
    expect(s.control!.joint_error).toHaveLength(8);
    expect(s.control!.tda_feasible).toBe(true);
    expect(s.pose_setpoint!.position).toEqual({ x: 0.5, y: 0, z: 1 });
    expect(s.pose_estimate!.orientation!.z).toBeCloseTo(0.005, 6);
    expect(s.io).toEqual({ water_jet_on: false, tool_axis_deployed: false });
  });

  test("geometry: cables, workspace, camera", () => {
    const g = decode<CellGeometry>("cell_geometry");
    expect(g.cell_name).toBe("romp");
    expect(g.cables).toHaveLength(8);
    expect(g.cables[0].exit_point).toEqual({ x: -2, y: -1.5, z: 2.5 });
    expect(g.cables[0].pulley_axis).toEqual({ x: 0, y: 0, z: 1 });
    expect(g.cables[0].pulley_radius).toBe(0.04);
    expect(g.workspace!.min).toEqual({ x: -1.6, y: -1.1, z: 0.2 });
    expect(g.workspace!.max).toEqual({ x: 1.6, y: 1.1, z: 2 });
    expect(g.camera!.stream_url).toBe("http://127.0.0.1:8081/stream.mjpg");
    expect(g.camera!.width).toBe(1280);
    expect(g.camera!.height).toBe(720);
    expect(g.camera!.horizontal_fov).toBe(1.2);
    expect(g.camera!.mount!.position).toEqual({ x: 0, y: 0, z: -0.1 });
    expect(g.magnet_count).toBe(4);
    expect(g.platform_size).toEqual({ x: 0.5, y: 0.4, z: 0.2 });
  });

  test("program, part event, session", () => {
    const p = decode<ProgramText>("cell_program");
    expect(p.name).toBe("pick_and_place");
    expect(p.builtin).toBe(true);
    expect(p.builtin_names).toEqual(["pick_and_place", "square"]);
    expect(p.text.split("\n")[1]).toBe("G0 X0 Y0 Z1000");
    const e = decode<PartEvent>("part_event");
    expect(e.kind).toBe("PART_EVENT_PICKED");
    expect(e.plate_id).toBe(7);
    expect(e.operator_name).toBe("alice");
    expect(e.program_line).toBe(3);
    expect(e.measured_mass).toBe(18.6);
    const session = decode<SessionState>("session_state");
    expect(session).toMatchObject({
      session_id: 3,
      role: "ROLE_OPERATOR",
      user_name: "alice",
      authenticated: true,
      lease_held: true,
      lease_held_by_you: true,
      lease_holder: "alice",
    });
  });

  test("client messages encode to the golden bytes", () => {
    const root = schemas.root(schemaBase64);
    const encode = (name: string, value: object) => {
      const { entry, bytes } = golden(name);
      expect(Array.from(encodeMessage(root.lookupType(entry.schemaName), value))).toEqual(Array.from(bytes));
    };
    const teleop = makeTeleopInput({ x: 1, y: -0.5, z: 0, yaw: 0.25 }, 0.5, true, 17);
    expect(teleop.twist).toEqual([0.5, -0.25, 0, 0, 0, 0.125]);
    encode("operator_teleop", teleop);
    encode("operator_magnets", { index: 2, on: true });
    encode("operator_safety_estop", { action: "SAFETY_ACTION_ESTOP" });
    encode("operator_io", { action: "IO_ACTION_WATER_JET", on: true });
    const half = Math.PI / 4;
    encode("operator_program", {
      action: "PROGRAM_ACTION_MOVE_TO",
      target: { position: { x: 0.3, y: -0.2, z: 1.1 }, orientation: { x: 0, y: 0, z: Math.sin(half), w: Math.cos(half) } },
    });
  });

  test("the hard-wired e-stop bytes are the golden e-stop", () => {
    expect(Array.from(golden("operator_safety_estop").bytes)).toEqual([0x08, 0x01]);
  });
});
