import { describe, expect, test } from "vitest";

import { gcodePath } from "../src/model/gcode_path";

describe("planned path preview from G-code", () => {
  test("ROWC test line in millimetres", () => {
    const text = "G21 G90 G61\nG0 X800 Y350 Z590 (start)\nG4 P1\nM8\nG1 X2200 F6000\nM9\nG0 X1500\nM2\n";
    const path = gcodePath(text);
    expect(path.map((p) => [p.x, p.y, p.z].map((v) => +v.toFixed(4)))).toEqual([
      [0.8, 0.35, 0.59],
      [2.2, 0.35, 0.59],
      [1.5, 0.35, 0.59],
    ]);
    expect(path.map((p) => p.line)).toEqual([2, 5, 7]);
    expect(path[2].rapid).toBe(true);
  });

  test("incremental moves, inches, comments, modal motion", () => {
    const path = gcodePath("G91 G20 ; inches\nG1 X1 (one inch)\nY2\n", { start: { x: 0, y: 0, z: 1 } });
    expect(path).toHaveLength(3);
    expect(path[1].x).toBeCloseTo(0.0254);
    expect(path[2].y).toBeCloseTo(0.0508);
    expect(path[2].z).toBe(1);
  });

  test("arcs become chords ending on the target", () => {
    const path = gcodePath("G21 G90 G17\nG0 X1000 Y0 Z500\nG3 X0 Y1000 I-1000 J0\n", { arcSegments: 36 });
    const last = path[path.length - 1];
    expect(last.x).toBeCloseTo(0);
    expect(last.y).toBeCloseTo(1);
    expect(path.length).toBeGreaterThan(5);
    for (const p of path.slice(1)) expect(Math.hypot(p.x, p.y)).toBeCloseTo(1, 6);
  });

  test("dwells and lines without axes add nothing", () => {
    expect(gcodePath("G4 P1\nM64 P0\n")).toEqual([]);
  });
});
