// Where things sit on the platform, in the platform frame F_p [m].
//
// CellGeometry gives the platform bounding box and, from gateways with the DDS bridge, where the
// magnets are (magnetPlacements). Without that list the HMI lays them out on the bottom face, one in the centre when the count is odd
// and the others on a circle (ROMP: 5 magnets = centre + 4 on the diagonals).
import type { Vector3 as Vec } from "./messages";

export const DEFAULT_PLATFORM_SIZE: Vec = { x: 0.5, y: 0.5, z: 0.3 };

export interface MagnetPlacement {
  centre: Vec; // [m] centre of the magnet face, platform frame
  radius: number; // [m] footprint radius
}

export function magnetLayout(count: number, platformSize: Vec): MagnetPlacement[] {
  const result: MagnetPlacement[] = [];
  if (count <= 0) {
    return result;
  }
  const bottom = -platformSize.z / 2;
  const half = Math.min(platformSize.x, platformSize.y) / 2;
  const radius = Math.max(0.02, Math.min(0.12, half * 0.22));
  let ring = count;
  if (count % 2 === 1) {
    result.push({ centre: { x: 0, y: 0, z: bottom }, radius });
    ring -= 1;
  }
  const ringRadius = half * 0.6;
  for (let i = 0; i < ring; ++i) {
    const angle = Math.PI / 4 + (2 * Math.PI * i) / ring;
    result.push({
      centre: { x: ringRadius * Math.cos(angle) * Math.SQRT2, y: ringRadius * Math.sin(angle) * Math.SQRT2, z: bottom },
      radius,
    });
  }
  // Keep the diagonal magnets inside the face.
  for (const magnet of result) {
    magnet.centre.x = Math.max(-platformSize.x / 2 + radius, Math.min(platformSize.x / 2 - radius, magnet.centre.x));
    magnet.centre.y = Math.max(-platformSize.y / 2 + radius, Math.min(platformSize.y / 2 - radius, magnet.centre.y));
  }
  return result;
}

/** The magnets of the geometry message when it lists them, else the default layout. */
export function magnetPlacements(
  geometry: { magnet_count: number; magnets?: { position: Vec | null; radius: number }[] },
  platformSize: Vec,
): MagnetPlacement[] {
  const listed = geometry.magnets ?? [];
  if (listed.length > 0 && listed.every((m) => m.position !== null)) {
    const fallback = magnetLayout(listed.length, platformSize);
    return listed.map((m, i) => ({
      centre: { ...(m.position as Vec) },
      radius: m.radius > 0 ? m.radius : (fallback[i]?.radius ?? 0.05),
    }));
  }
  return magnetLayout(geometry.magnet_count, platformSize);
}

/** Platform box: the advertised size, else the bounding box of the cable anchors, else a default. */
export function platformSizeFrom(size: Vec | null | undefined, anchors: (Vec | null)[]): Vec {
  if (size && size.x > 0 && size.y > 0 && size.z > 0) {
    return size;
  }
  const valid = anchors.filter((a): a is Vec => a !== null);
  if (valid.length >= 2) {
    const extent = (key: "x" | "y" | "z") =>
      Math.max(...valid.map((a) => a[key])) - Math.min(...valid.map((a) => a[key]));
    const box = { x: extent("x"), y: extent("y"), z: extent("z") };
    if (box.x > 0.01 && box.y > 0.01) {
      return { x: box.x, y: box.y, z: Math.max(box.z, 0.1) };
    }
  }
  return DEFAULT_PLATFORM_SIZE;
}
