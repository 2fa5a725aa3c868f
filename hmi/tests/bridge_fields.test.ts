// The hmi.proto fields added with the gateway's DDS bridge, read from the golden messages the way
// the views read them: magnet geometry, cable tangent points, the planned path, the pose source.
import { readFileSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";

import { describe, expect, test } from "vitest";

import { SchemaCache, decodeMessage } from "../src/connection/schema";
import type { CellGeometry, CellSnapshot, ProgramText } from "../src/model/messages";
import { magnetLayout, magnetPlacements } from "../src/model/platform_layout";

const GOLDEN_DIR = process.env.CDPR_GOLDEN_DIR ?? join(dirname(fileURLToPath(import.meta.url)), "..", "..", "tests", "data", "hmi");
const manifest = JSON.parse(readFileSync(join(GOLDEN_DIR, "manifest.json"), "utf8")) as {
  descriptorSet: string;
  messages: { name: string; file: string; schemaName: string }[];
};
const schemaBase64 = Buffer.from(readFileSync(join(GOLDEN_DIR, manifest.descriptorSet))).toString("base64");
const schemas = new SchemaCache();

function decode<T>(name: string): T {
  const entry = manifest.messages.find((m) => m.name === name);
  if (!entry) throw new Error(`golden message ${name} missing`);
  return decodeMessage<T>(schemas.type(schemaBase64, entry.schemaName), new Uint8Array(readFileSync(join(GOLDEN_DIR, entry.file))));
}

describe("DDS bridge fields", () => {
  test("magnets are placed where the geometry says, else by the default layout", () => {
    const g = decode<CellGeometry>("cell_geometry");
    expect(g.magnets).toHaveLength(4);
    const size = g.platform_size!;
    const placements = magnetPlacements(g, size);
    expect(placements).toHaveLength(4);
    expect(placements[1].centre).toEqual({ x: -0.15, y: 0.1, z: -0.1 });
    expect(placements[1].radius).toBe(0.05);
    expect(magnetPlacements({ magnet_count: 5, magnets: [] }, size)).toEqual(magnetLayout(5, size));
  });

  test("cables carry the tangent point and the anchor in the base frame", () => {
    const s = decode<CellSnapshot>("cell_snapshot");
    expect(s.pose_source).toBe("POSE_SOURCE_ESTIMATE");
    for (const cable of s.cables) {
      expect(cable.tangent_point).not.toBeNull();
      expect(cable.anchor_point).not.toBeNull();
      // The tangent point lies 4 cm from the exit point along the cable direction (example data).
      const t = cable.tangent_point!;
      const a = cable.anchor_point!;
      const d = cable.direction!;
      const along = (a.x - t.x) * d.x + (a.y - t.y) * d.y + (a.z - t.z) * d.z;
      expect(along).toBeGreaterThan(0);
    }
  });

  test("the loaded program carries its planned path", () => {
    const p = decode<ProgramText>("cell_program");
    expect(p.planned_path).toHaveLength(4);
    expect(p.planned_path![3].position).toEqual({ x: 0.5, y: 0.2, z: 0.8 });
    expect(p.planned_path![0].line).toBe(2);
    expect(p.planned_duration).toBe(12.5);
  });
});
