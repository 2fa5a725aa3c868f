// Plain operator language for the states of the cell.
import type { CalibrationStatus, MotionStateKind, PartEventKind, SafetyStateKind, StopCategory } from "./messages";

export type StateTone = "ok" | "warn" | "alarm" | "idle";

export function safetyLabel(state: SafetyStateKind | undefined): { text: string; tone: StateTone } {
  switch (state) {
    case "SAFETY_STATE_OPERATIONAL":
      return { text: "Ready: drives on, motion allowed", tone: "ok" };
    case "SAFETY_STATE_STOPPING":
      return { text: "Stopping", tone: "warn" };
    case "SAFETY_STATE_STOPPED":
      return { text: "Stopped: drives off, brakes on", tone: "alarm" };
    default:
      return { text: "Safety state unknown: treat the cell as stopped", tone: "alarm" };
  }
}

export function stopCategoryLabel(category: StopCategory | undefined): string {
  switch (category) {
    case "STOP_CATEGORY_0":
      return "immediate stop (drives off, brakes on)";
    case "STOP_CATEGORY_1":
      return "controlled stop, then drives off and brakes on";
    default:
      return "";
  }
}

export function motionLabel(state: MotionStateKind | undefined): string {
  switch (state) {
    case "MOTION_STATE_IDLE":
      return "Idle";
    case "MOTION_STATE_RUNNING":
      return "Running program";
    case "MOTION_STATE_PAUSED":
      return "Program paused";
    case "MOTION_STATE_HOMING":
      return "Going home";
    case "MOTION_STATE_MOVING_TO":
      return "Moving to target";
    case "MOTION_STATE_TELEOP":
      return "Manual control (joystick)";
    case "MOTION_STATE_STOPPING":
      return "Stopping motion";
    case "MOTION_STATE_ERROR":
      return "Program error";
    default:
      return "Motion state unknown";
  }
}

export function partEventLabel(kind: PartEventKind): string {
  switch (kind) {
    case "PART_EVENT_PICKED":
      return "Picked";
    case "PART_EVENT_PLACED":
      return "Placed";
    case "PART_EVENT_DROPPED":
      return "Dropped";
    case "PART_EVENT_REJECTED":
      return "Rejected (mass does not match)";
    default:
      return "Unknown";
  }
}

/** Stable colour per plate category (the same category keeps its colour across reloads). */
const CATEGORY_PALETTE = [0x4aa3ff, 0xff7a45, 0xb38cff, 0x3cd6c4, 0xf25ca2, 0xd9d14a, 0x8fd14f, 0xff4f4f];

export function categoryColour(category: string): number {
  let hash = 2166136261;
  for (let i = 0; i < category.length; ++i) {
    hash ^= category.charCodeAt(i);
    hash = Math.imul(hash, 16777619) >>> 0;
  }
  return CATEGORY_PALETTE[hash % CATEGORY_PALETTE.length];
}

/** The text of a calibration status for the maintainer (pure, tested). */
export function calibrationText(status: CalibrationStatus | null | undefined): string {
  if (!status || (!status.active && !status.step)) return "No manual calibration run yet.";
  if (status.active) return `${status.instruction} (${status.step}, ${Math.round(100 * (status.progress ?? 0))} %)`;
  if (status.failure) return `Stopped: ${status.failure}`;
  const tensions = (status.tensions ?? []).map((t) => t.toFixed(0)).join(" ");
  return `Done: pre-tensions ${tensions} N${status.file ? `, written to ${status.file}` : " (not saved: no file configured)"}`;
}
