// The work coordinate system of the running program line (MotionStatus.work_offset, filled by
// cdpr-trajectory; docs/gcode.md "Work offsets"), as the program panel shows it.
import type { WorkOffset } from "./messages";

const DEGREES_PER_RADIAN = 180 / Math.PI;

/** "G55 pane 2 · zero (1.300, 0.350, 0.700) m" (+ " · rotated 30.0°"); "G53 cell coordinates". */
export function formatWorkOffset(offset: WorkOffset | null | undefined): string {
  if (!offset || !offset.code) return "";
  if (offset.code === "G53") return "G53 cell coordinates";
  const o = offset.origin ?? { x: 0, y: 0, z: 0 };
  const piece = offset.work_piece ? ` ${offset.work_piece}` : "";
  const rotation = offset.rotation * DEGREES_PER_RADIAN;
  const rotated = Math.abs(rotation) >= 0.05 ? ` · rotated ${rotation.toFixed(1)}°` : "";
  return `${offset.code}${piece} · zero (${o.x.toFixed(3)}, ${o.y.toFixed(3)}, ${o.z.toFixed(3)}) m${rotated}`;
}
