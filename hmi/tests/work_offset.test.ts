// The program panel's text of the active work offset (MotionStatus.work_offset).
import { describe, expect, test } from "vitest";

import { formatWorkOffset } from "../src/model/work_offset";

describe("formatWorkOffset", () => {
  test("names the system, the work piece and the program zero", () => {
    expect(
      formatWorkOffset({ code: "G56", work_piece: "pane 2", origin: { x: 1.3, y: 0.35, z: 0.7 }, rotation: 0 }),
    ).toBe("G56 pane 2 · zero (1.300, 0.350, 0.700) m");
  });
  test("adds the rotation about z in degrees", () => {
    expect(
      formatWorkOffset({ code: "G58", work_piece: "", origin: { x: 0, y: -0.5, z: 1 }, rotation: Math.PI / 6 }),
    ).toBe("G58 · zero (0.000, -0.500, 1.000) m · rotated 30.0°");
  });
  test("G53 is cell coordinates; no offset is no text", () => {
    expect(formatWorkOffset({ code: "G53", work_piece: "", origin: null, rotation: 0 })).toBe("G53 cell coordinates");
    expect(formatWorkOffset(null)).toBe("");
    expect(formatWorkOffset(undefined)).toBe("");
  });
});
