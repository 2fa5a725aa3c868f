import { describe, expect, test } from "vitest";

import { LEVEL_COLOURS, tensionColour, tensionLevel } from "../src/model/tension";

describe("tension colour thresholds", () => {
  // ROMP: min 50 N, max 2667 N. Amber within 10 % of a limit value: below 55 N or above 2400.3 N.
  const min = 50;
  const max = 2667;

  test("green inside the band", () => {
    expect(tensionLevel(500, min, max)).toBe("ok");
    expect(tensionLevel(55.01, min, max)).toBe("ok");
    expect(tensionLevel(2400, min, max)).toBe("ok");
  });

  test("amber within 10 % of min or max", () => {
    expect(tensionLevel(54.9, min, max)).toBe("near");
    expect(tensionLevel(50.01, min, max)).toBe("near");
    expect(tensionLevel(2401, min, max)).toBe("near");
    expect(tensionLevel(2666.9, min, max)).toBe("near");
  });

  test("red at or past a limit", () => {
    expect(tensionLevel(50, min, max)).toBe("limit");
    expect(tensionLevel(0, min, max)).toBe("limit");
    expect(tensionLevel(-3, min, max)).toBe("limit");
    expect(tensionLevel(2667, min, max)).toBe("limit");
    expect(tensionLevel(5000, min, max)).toBe("limit");
  });

  test("ROWC band 10..150 N", () => {
    expect(tensionLevel(10.5, 10, 150)).toBe("near");
    expect(tensionLevel(11.5, 10, 150)).toBe("ok");
    expect(tensionLevel(136, 10, 150)).toBe("near");
    expect(tensionLevel(134, 10, 150)).toBe("ok");
    expect(tensionLevel(150, 10, 150)).toBe("limit");
  });

  test("grey without a tension or a valid band", () => {
    expect(tensionLevel(NaN, min, max)).toBe("unknown");
    expect(tensionLevel(100, 0, 0)).toBe("unknown");
    expect(tensionLevel(100, 200, 100)).toBe("unknown");
  });

  test("colours", () => {
    expect(tensionColour(500, min, max)).toBe(LEVEL_COLOURS.ok);
    expect(tensionColour(2500, min, max)).toBe(LEVEL_COLOURS.near);
    expect(tensionColour(3000, min, max)).toBe(LEVEL_COLOURS.limit);
    expect(new Set(Object.values(LEVEL_COLOURS)).size).toBe(4);
  });
});
