import { describe, expect, test } from "vitest";

import {
  applyDeadband,
  axesFromGamepad,
  axesFromKeys,
  clip,
  combineAxes,
  makeTeleopInput,
  NO_AXES,
} from "../src/model/teleop";

describe("teleop input mapping", () => {
  test("no dead-man: zero twist, dead_man false, whatever the sticks say", () => {
    const input = makeTeleopInput({ x: 1, y: -1, z: 0.5, yaw: 1 }, 1, false, 5);
    expect(input).toEqual({ twist: [0, 0, 0, 0, 0, 0], dead_man: false, seq: 5 });
  });

  test("dead-man held: axes times speed scale, roll and pitch zero", () => {
    const input = makeTeleopInput({ x: 0.8, y: -0.4, z: 0.2, yaw: -1 }, 0.5, true, 6);
    expect(input.dead_man).toBe(true);
    expect(input.seq).toBe(6);
    expect(input.twist).toHaveLength(6);
    expect(input.twist[0]).toBeCloseTo(0.4);
    expect(input.twist[1]).toBeCloseTo(-0.2);
    expect(input.twist[2]).toBeCloseTo(0.1);
    expect(input.twist[3]).toBe(0);
    expect(input.twist[4]).toBe(0);
    expect(input.twist[5]).toBeCloseTo(-0.5);
  });

  test("clipping to [-1, 1] and scale clamped to [0, 1]", () => {
    expect(makeTeleopInput({ x: 3, y: -7, z: 1, yaw: 0 }, 1, true, 1).twist).toEqual([1, -1, 1, 0, 0, 0]);
    expect(makeTeleopInput({ x: 1, y: -1, z: 0, yaw: 0 }, 2, true, 1).twist).toEqual([1, -1, 0, 0, 0, 0]);
    expect(makeTeleopInput({ x: 1, y: 1, z: 1, yaw: 1 }, -1, true, 1).twist).toEqual([0, 0, 0, 0, 0, 0]);
    expect(makeTeleopInput({ x: NaN, y: Infinity, z: 0.5, yaw: 0 }, 1, true, 1).twist).toEqual([0, 0, 0.5, 0, 0, 0]); // non-finite: 0
    expect(clip(NaN)).toBe(0);
  });

  test("no negative zero on the wire", () => {
    const twist = makeTeleopInput({ x: -0, y: 0, z: 0, yaw: -0 }, 0.5, true, 1).twist;
    for (const v of twist) expect(Object.is(v, -0)).toBe(false);
  });

  test("keyboard: WASD, arrows, Q/E; opposite keys cancel", () => {
    expect(axesFromKeys(["KeyW"])).toEqual({ x: 0, y: 1, z: 0, yaw: 0 });
    expect(axesFromKeys(["KeyA", "KeyS"])).toEqual({ x: -1, y: -1, z: 0, yaw: 0 });
    expect(axesFromKeys(["KeyD", "ArrowUp", "KeyQ"])).toEqual({ x: 1, y: 0, z: 1, yaw: 1 });
    expect(axesFromKeys(["KeyE", "ArrowDown"])).toEqual({ x: 0, y: 0, z: -1, yaw: -1 });
    expect(axesFromKeys(["KeyW", "KeyS"])).toEqual({ x: 0, y: 0, z: 0, yaw: 0 });
    expect(axesFromKeys(["KeyQ", "ArrowLeft"]).yaw).toBe(1); // clipped
    expect(axesFromKeys(["Space", "KeyX"])).toEqual(NO_AXES);
  });

  test("gamepad: standard mapping, dead band, shoulder dead-man", () => {
    const released = { pressed: false, value: 0 };
    const buttons = Array.from({ length: 8 }, () => released);
    const pad = { axes: [0.05, -1, -0.5, 0.5], buttons };
    const mapped = axesFromGamepad(pad);
    expect(mapped.deadMan).toBe(false);
    expect(mapped.axes.x).toBe(0); // inside the dead band
    expect(mapped.axes.y).toBeCloseTo(1); // stick up = +y
    expect(mapped.axes.yaw).toBeGreaterThan(0); // right stick left = counter-clockwise
    expect(mapped.axes.z).toBeLessThan(0); // right stick down = down
    const held = [...buttons];
    held[4] = { pressed: true, value: 1 };
    expect(axesFromGamepad({ axes: [0, 0, 0, 0], buttons: held }).deadMan).toBe(true);
    const trigger = [...buttons];
    trigger[7] = { pressed: false, value: 0.8 };
    expect(axesFromGamepad({ axes: [0, 0, 0, 0], buttons: trigger }).deadMan).toBe(true);
  });

  test("dead band rescales to full deflection", () => {
    expect(applyDeadband(0.1, 0.12)).toBe(0);
    expect(applyDeadband(1, 0.12)).toBeCloseTo(1);
    expect(applyDeadband(-1, 0.12)).toBeCloseTo(-1);
    expect(applyDeadband(0.56, 0.12)).toBeCloseTo(0.5);
  });

  test("devices add up and are clipped", () => {
    const sum = combineAxes({ x: 0.8, y: 0, z: 0, yaw: 0 }, { x: 0.8, y: -0.3, z: 0, yaw: 0 }, { x: 0, y: 0, z: 2, yaw: -5 });
    expect(sum).toEqual({ x: 1, y: -0.3, z: 1, yaw: -1 });
  });
});
