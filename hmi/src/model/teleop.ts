// Teleoperation input mapping: pure functions from the operator devices (gamepad, on-screen
// joystick, keyboard) to the TeleopInput of /operator/teleop. No DOM here, so it is unit-tested.
//
// Axes are normalized twist components [vx, vy, vz, wx, wy, wz] in the base frame as seen from the
// top view: +x to the right of the screen, +y up the screen, +z up, +yaw counter-clockwise. Roll
// and pitch (wx, wy) are not teleoperated from the HMI and stay 0.

export type Twist = [number, number, number, number, number, number];

export const ZERO_TWIST: Readonly<Twist> = [0, 0, 0, 0, 0, 0];

export function clip(value: number, low = -1, high = 1): number {
  if (!Number.isFinite(value)) {
    return 0;
  }
  return Math.min(high, Math.max(low, value));
}

/** Dead band with rescaling so the output still reaches 1 at full deflection. */
export function applyDeadband(value: number, deadband: number): number {
  if (!Number.isFinite(value)) {
    return 0;
  }
  const magnitude = Math.abs(value);
  if (magnitude <= deadband) {
    return 0;
  }
  return (Math.sign(value) * (Math.min(magnitude, 1) - deadband)) / (1 - deadband);
}

/** The four axes an operator commands. */
export interface OperatorAxes {
  x: number; // [1] right
  y: number; // [1] up the screen
  z: number; // [1] up
  yaw: number; // [1] counter-clockwise
}

export const NO_AXES: Readonly<OperatorAxes> = { x: 0, y: 0, z: 0, yaw: 0 };

/** Keyboard: WASD in the plane, arrows up/down for height, Q/E and arrows left/right for yaw. */
export const KEY_BINDINGS: Record<string, Partial<OperatorAxes>> = {
  KeyD: { x: 1 },
  KeyA: { x: -1 },
  KeyW: { y: 1 },
  KeyS: { y: -1 },
  ArrowUp: { z: 1 },
  ArrowDown: { z: -1 },
  KeyQ: { yaw: 1 },
  ArrowLeft: { yaw: 1 },
  KeyE: { yaw: -1 },
  ArrowRight: { yaw: -1 },
};

/** Space is the keyboard dead-man. */
export const DEAD_MAN_KEY = "Space";

export function axesFromKeys(pressed: Iterable<string>): OperatorAxes {
  const axes: OperatorAxes = { ...NO_AXES };
  for (const code of pressed) {
    const binding = KEY_BINDINGS[code];
    if (!binding) {
      continue;
    }
    axes.x += binding.x ?? 0;
    axes.y += binding.y ?? 0;
    axes.z += binding.z ?? 0;
    axes.yaw += binding.yaw ?? 0;
  }
  return clipAxes(axes);
}

/** Subset of the browser Gamepad the mapping needs (standard mapping). */
export interface GamepadLike {
  axes: readonly number[];
  buttons: readonly { pressed: boolean; value: number }[];
  mapping?: string;
}

export const GAMEPAD_DEADBAND = 0.12;

/**
 * Standard gamepad: left stick x/y in the plane, right stick vertical for height and horizontal
 * for yaw; either shoulder button (LB/RB, buttons 4/5) or a trigger pulled past half (6/7) is the
 * dead-man.
 */
export function axesFromGamepad(pad: GamepadLike): { axes: OperatorAxes; deadMan: boolean } {
  const axis = (i: number) => applyDeadband(pad.axes[i] ?? 0, GAMEPAD_DEADBAND);
  const button = (i: number, threshold = 0.5) => {
    const b = pad.buttons[i];
    return b !== undefined && (b.pressed || b.value > threshold);
  };
  return {
    axes: clipAxes({ x: axis(0), y: -axis(1), z: -axis(3), yaw: -axis(2) }),
    deadMan: button(4) || button(5) || button(6) || button(7),
  };
}

export function clipAxes(a: OperatorAxes): OperatorAxes {
  return { x: clip(a.x), y: clip(a.y), z: clip(a.z), yaw: clip(a.yaw) };
}

/** Sum of several devices, clipped per axis. */
export function combineAxes(...sources: OperatorAxes[]): OperatorAxes {
  const sum: OperatorAxes = { ...NO_AXES };
  for (const s of sources) {
    sum.x += clip(s.x);
    sum.y += clip(s.y);
    sum.z += clip(s.z);
    sum.yaw += clip(s.yaw);
  }
  return clipAxes(sum);
}

/**
 * The message sent on /operator/teleop. Without the dead-man the twist is zero whatever the
 * devices say; with it each component is the device axis times the speed scale, clipped to [-1, 1].
 */
export function makeTeleopInput(
  axes: OperatorAxes,
  speedScale: number, // [1] 0..1
  deadMan: boolean,
  seq: number,
): { twist: Twist; dead_man: boolean; seq: number } {
  const scale = clip(speedScale, 0, 1);
  const twist: Twist = deadMan
    ? [clip(axes.x * scale), clip(axes.y * scale), clip(axes.z * scale), 0, 0, clip(axes.yaw * scale)]
    : [0, 0, 0, 0, 0, 0];
  // -0 encodes as a non-default double in proto3; keep the wire bytes canonical.
  for (let i = 0; i < twist.length; ++i) {
    if (Object.is(twist[i], -0)) {
      twist[i] = 0;
    }
  }
  return { twist, dead_man: deadMan, seq };
}

/** Period of the teleop stream while the dead-man is held: ~30 Hz (the gateway wants >= 20 Hz). */
export const TELEOP_PERIOD_MS = 33;
