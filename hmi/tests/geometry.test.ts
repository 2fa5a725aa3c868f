import { Vector3 } from "three";
import { describe, expect, test } from "vitest";

import { backoffDelayMs, gatewayUrl, redactToken, tokenFromSearch } from "../src/connection/url";
import { magnetLayout, platformSizeFrom } from "../src/model/platform_layout";
import { cableTangentPoint, composePoses, swivelAngleTowards, swivelDirection } from "../src/model/pose_math";
import { permissionsFor } from "../src/model/roles";

describe("pulley geometry", () => {
  const exit = new Vector3(1, 1, 3);
  const axis = new Vector3(0, 0, 1);

  test("swivel angle 0 is base x, counter-clockwise about the axis", () => {
    expect(swivelDirection(axis, 0).distanceTo(new Vector3(1, 0, 0))).toBeLessThan(1e-12);
    expect(swivelDirection(axis, Math.PI / 2).distanceTo(new Vector3(0, 1, 0))).toBeLessThan(1e-12);
    expect(swivelAngleTowards(exit, axis, new Vector3(1, 3, 0))).toBeCloseTo(Math.PI / 2);
  });

  test("tangent point: on the groove circle, the cable tangent to it", () => {
    const radius = 0.075;
    const anchor = new Vector3(2, 1, 1);
    const swivel = swivelAngleTowards(exit, axis, anchor);
    const tangent = cableTangentPoint(exit, axis, swivel, radius, anchor);
    const centre = exit.clone().addScaledVector(swivelDirection(axis, swivel), radius);
    expect(tangent.distanceTo(centre)).toBeCloseTo(radius, 9);
    const radial = tangent.clone().sub(centre);
    const cable = anchor.clone().sub(tangent);
    expect(radial.dot(cable)).toBeCloseTo(0, 9);
    // The cable leaves on the far side of the groove, towards the anchor and below the top.
    expect(tangent.x).toBeGreaterThan(centre.x);
    expect(tangent.z).toBeGreaterThan(exit.z - radius);
  });

  test("point pulleys leave at the exit point", () => {
    expect(cableTangentPoint(exit, axis, 0, 0, new Vector3(0, 0, 0)).equals(exit)).toBe(true);
  });

  test("camera pose = platform pose composed with the mount", () => {
    const platform = { position: { x: 1, y: 2, z: 1.5 }, orientation: { x: 0, y: 0, z: Math.SQRT1_2, w: Math.SQRT1_2 } };
    const mount = { position: { x: 0.1, y: 0, z: -0.2 }, orientation: { x: 0, y: 0, z: 0, w: 1 } };
    const position = new Vector3().setFromMatrixPosition(composePoses(platform, mount));
    expect(position.x).toBeCloseTo(1);
    expect(position.y).toBeCloseTo(2.1);
    expect(position.z).toBeCloseTo(1.3);
  });
});

describe("platform layout", () => {
  test("ROMP: 5 magnets, centre plus 4, on the bottom face", () => {
    const size = { x: 1.5, y: 1.5, z: 1 };
    const magnets = magnetLayout(5, size);
    expect(magnets).toHaveLength(5);
    expect(magnets[0].centre).toEqual({ x: 0, y: 0, z: -0.5 });
    for (const m of magnets) {
      expect(Math.abs(m.centre.x) + m.radius).toBeLessThanOrEqual(0.75 + 1e-9);
      expect(m.centre.z).toBe(-0.5);
    }
    expect(magnetLayout(0, size)).toEqual([]);
  });

  test("platform size from the anchors when not given", () => {
    const size = platformSizeFrom(null, [
      { x: -0.21, y: 0.19, z: -0.24 },
      { x: 0.21, y: -0.19, z: 0.24 },
    ]);
    expect(size.x).toBeCloseTo(0.42);
    expect(size.y).toBeCloseTo(0.38);
    expect(size.z).toBeCloseTo(0.48);
  });
});

describe("connection", () => {
  test("ws URL from the page URL, token as query parameter", () => {
    expect(gatewayUrl({ protocol: "http:", host: "10.0.0.5:8765", search: "?token=abc" }, "abc")).toBe("ws://10.0.0.5:8765/?token=abc");
    expect(gatewayUrl({ protocol: "https:", host: "cell.local", search: "" }, "t/+=")).toBe("wss://cell.local/?token=t%2F%2B%3D");
    expect(gatewayUrl({ protocol: "http:", host: "localhost:5173", search: "?gateway=127.0.0.1:8765" }, null)).toBe("ws://127.0.0.1:8765/");
    expect(tokenFromSearch("?token=secret&x=1")).toBe("secret");
    expect(tokenFromSearch("?token=")).toBeNull();
    expect(redactToken("ws://h/?token=secret&a=1")).toBe("ws://h/?token=***&a=1");
  });

  test("backoff doubles from 0.5 s to 10 s", () => {
    const none = () => 0;
    expect([0, 1, 2, 3, 4, 5, 6].map((a) => backoffDelayMs(a, none))).toEqual([500, 1000, 2000, 4000, 8000, 10000, 10000]);
    expect(backoffDelayMs(0, () => 1)).toBe(600);
  });

  test("roles", () => {
    expect(permissionsFor({ role: "ROLE_VIEWER", authenticated: true })).toEqual({ estop: true, operate: false, reset: false });
    expect(permissionsFor({ role: "ROLE_VIEWER", authenticated: false })).toEqual({ estop: false, operate: false, reset: false });
    expect(permissionsFor({ role: "ROLE_OPERATOR", authenticated: true })).toEqual({ estop: true, operate: true, reset: false });
    expect(permissionsFor({ role: "ROLE_MAINTAINER", authenticated: true })).toEqual({ estop: true, operate: true, reset: true });
  });
});
