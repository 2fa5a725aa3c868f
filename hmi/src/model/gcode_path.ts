// Planned path preview of a G-code program: the polyline of the programmed positions, for the 3D
// view only (the trajectory service plans the real motion). Understands the subset the cell
// programs use: G20/G21 units, G90/G91 modes, G0/G1 lines, G2/G3 arcs in G17/G18/G19 with I J K
// centres (drawn as chords), N line numbers, ( ) and ; comments. Other words are ignored.

export interface PathPoint {
  x: number; // [m]
  y: number; // [m]
  z: number; // [m]
  line: number; // 1-based program line that ends at this point
  rapid: boolean; // reached by G0
}

const WORD = /([A-Za-z])\s*([-+]?(?:\d+\.?\d*|\.\d+))/g;

function stripComments(line: string): string {
  return line.replace(/\([^)]*\)/g, " ").replace(/;.*$/, " ");
}

export interface PathOptions {
  start?: { x: number; y: number; z: number }; // [m] position before the first move
  arcSegments?: number; // chords per full circle
}

export function gcodePath(text: string, options: PathOptions = {}): PathPoint[] {
  const points: PathPoint[] = [];
  const position = { ...(options.start ?? { x: 0, y: 0, z: 0 }) };
  let unit = 1e-3; // G21 (mm) by default
  let absolute = true;
  let motion = -1;
  let plane = 17;
  let known = options.start !== undefined;
  const arcSegments = options.arcSegments ?? 72;
  const lines = text.split(/\r?\n/);
  for (let index = 0; index < lines.length; ++index) {
    const words = new Map<string, number>();
    const gcodes: number[] = [];
    for (const match of stripComments(lines[index]).matchAll(WORD)) {
      const letter = match[1].toUpperCase();
      const value = Number(match[2]);
      if (letter === "G") {
        gcodes.push(value);
      } else {
        words.set(letter, value);
      }
    }
    for (const g of gcodes) {
      if (g === 20) unit = 0.0254;
      else if (g === 21) unit = 1e-3;
      else if (g === 90) absolute = true;
      else if (g === 91) absolute = false;
      else if (g === 17 || g === 18 || g === 19) plane = g;
      else if (g === 0 || g === 1 || g === 2 || g === 3) motion = g;
    }
    const hasAxis = words.has("X") || words.has("Y") || words.has("Z");
    if (!hasAxis || motion < 0 || gcodes.some((g) => g === 4 || g === 28 || g === 92)) {
      continue;
    }
    const target = { ...position };
    for (const axis of ["X", "Y", "Z"] as const) {
      const value = words.get(axis);
      if (value !== undefined) {
        const key = axis.toLowerCase() as "x" | "y" | "z";
        target[key] = absolute ? value * unit : position[key] + value * unit;
      }
    }
    const line = index + 1;
    if (!known) {
      // The first programmed position starts the preview.
      points.push({ ...target, line, rapid: motion === 0 });
      known = true;
    } else if (motion === 2 || motion === 3) {
      for (const p of arcPoints(position, target, words, unit, plane, motion === 2, arcSegments)) {
        points.push({ ...p, line, rapid: false });
      }
    } else {
      if (points.length === 0) {
        points.push({ ...position, line, rapid: motion === 0 });
      }
      points.push({ ...target, line, rapid: motion === 0 });
    }
    Object.assign(position, target);
  }
  return points;
}

type P3 = { x: number; y: number; z: number };

function arcPoints(
  from: P3,
  to: P3,
  words: Map<string, number>,
  unit: number,
  plane: number,
  clockwise: boolean,
  segmentsPerCircle: number,
): P3[] {
  // In-plane axes (a, b) and the normal axis c of the selected plane.
  const [a, b, c, ia, ib] =
    plane === 18
      ? (["z", "x", "y", "K", "I"] as const)
      : plane === 19
        ? (["y", "z", "x", "J", "K"] as const)
        : (["x", "y", "z", "I", "J"] as const);
  const ca = from[a] + (words.get(ia) ?? 0) * unit;
  const cb = from[b] + (words.get(ib) ?? 0) * unit;
  const radius = Math.hypot(from[a] - ca, from[b] - cb);
  if (!(radius > 0)) {
    return [to];
  }
  const start = Math.atan2(from[b] - cb, from[a] - ca);
  let end = Math.atan2(to[b] - cb, to[a] - ca);
  if (clockwise) {
    while (end >= start) end -= 2 * Math.PI;
  } else {
    while (end <= start) end += 2 * Math.PI;
  }
  const sweep = end - start;
  const count = Math.max(2, Math.ceil((Math.abs(sweep) / (2 * Math.PI)) * segmentsPerCircle));
  const result: P3[] = [];
  for (let i = 1; i <= count; ++i) {
    const s = i / count;
    const angle = start + sweep * s;
    const p = { x: 0, y: 0, z: 0 };
    p[a] = ca + radius * Math.cos(angle);
    p[b] = cb + radius * Math.sin(angle);
    p[c] = from[c] + (to[c] - from[c]) * s;
    result.push(p);
  }
  result[result.length - 1] = { ...to };
  return result;
}
