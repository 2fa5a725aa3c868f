// Plain-object shapes of the decoded hmi.proto messages (idl/proto/hmi.proto, package cdpr.hmi).
//
// Decoding (connection/schema.ts) uses protobufjs `toObject` with defaults, arrays, enums as their
// names and 64-bit integers as numbers, so every scalar is present and field names stay as in the
// .proto file (snake_case). Sub-messages that were not set decode as null.

export interface Vector3 {
  x: number;
  y: number;
  z: number;
}

export interface Quaternion {
  x: number;
  y: number;
  z: number;
  w: number;
}

export interface Pose {
  position: Vector3 | null; // [m]
  orientation: Quaternion | null;
}

export type Role = "ROLE_UNSPECIFIED" | "ROLE_VIEWER" | "ROLE_OPERATOR" | "ROLE_MAINTAINER";

export interface CableState {
  direction: Vector3 | null;
  tension: number; // [N]
  tension_min: number; // [N]
  tension_max: number; // [N]
  swivel_angle: number; // [rad]
  tension_measured: boolean;
  length: number; // [m]
  tangent_point?: Vector3 | null; // [m] base frame: where the cable leaves the pulley (IGM II); null when unknown
  anchor_point?: Vector3 | null; // [m] base frame: platform anchor at the displayed pose
}

export interface MagnetState {
  index: number;
  on: boolean;
  plate_attached: boolean;
  plate_id: number;
  plate_category: string;
}

export interface Plate {
  id: number;
  category: string;
  pose: Pose | null;
  size: Vector3 | null; // [m]
  mass: number; // [kg]
  attached: boolean;
  name?: string; // plate name of the cell file (e.g. "M2")
}

export interface PayloadState {
  mass: number; // [kg]
  centre_of_mass: Vector3 | null; // [m] platform frame
  valid: boolean;
  source: string;
}

export type SafetyStateKind =
  | "SAFETY_STATE_UNKNOWN"
  | "SAFETY_STATE_OPERATIONAL"
  | "SAFETY_STATE_STOPPING"
  | "SAFETY_STATE_STOPPED";

export type StopCategory = "STOP_CATEGORY_NONE" | "STOP_CATEGORY_0" | "STOP_CATEGORY_1";

export interface SafetyStatus {
  state: SafetyStateKind;
  stop_category: StopCategory;
  causes: string[];
  latched: boolean;
  reset_allowed: boolean;
  seq: number;
  cause_details?: SafetyCauseDetail[]; // the same causes, oldest first, with their details
}

/** One latched cause (hmi.proto SafetyCauseDetail). */
export interface SafetyCauseDetail {
  text: string;
  category: StopCategory; // the stop this cause triggered
  age_s: number; // [s] drive time since the cause was raised, at the snapshot
  active: boolean; // the condition is still present
  cycle: number;
}

/** The simulated drives' pacing (hmi.proto Pacing). */
export interface Pacing {
  realtime_factor: number; // drive time / wall time over the last 2 s
  longest_stall_ms: number; // [ms]
  stalls: number;
}

export type MotionStateKind =
  | "MOTION_STATE_UNKNOWN"
  | "MOTION_STATE_IDLE"
  | "MOTION_STATE_RUNNING"
  | "MOTION_STATE_PAUSED"
  | "MOTION_STATE_HOMING"
  | "MOTION_STATE_MOVING_TO"
  | "MOTION_STATE_TELEOP"
  | "MOTION_STATE_STOPPING"
  | "MOTION_STATE_ERROR";

export interface ProgramError {
  line: number;
  column: number;
  text: string;
}

export interface WorkOffset {
  code: string; // "G54" .. "G59.3", "G53" = cell coordinates
  work_piece: string; // e.g. "pane 2"; may be empty
  origin: Vector3 | null; // [m] the program's zero in the base frame
  rotation: number; // [rad] about the base frame's z axis
}

export interface MotionStatus {
  state: MotionStateKind;
  program_name: string;
  running_line: number;
  progress: number;
  error: ProgramError | null;
  target?: Pose | null; // move-to / home target while moving there
  work_offset?: WorkOffset | null; // work coordinate system of the running line
}

export interface ControlFigures {
  joint_error: number[]; // [rad]
  alpha: number[];
  tda_feasible: boolean;
  tda_feasible_area: number;
  compute_time: number; // [s]
}

export interface TeleopStatus {
  lease_held: boolean;
  lease_holder: string;
}

export interface IoStatus {
  water_jet_on: boolean;
  tool_axis_deployed: boolean;
}

export type PoseSource = "POSE_SOURCE_UNKNOWN" | "POSE_SOURCE_ESTIMATE" | "POSE_SOURCE_SETPOINT";

export interface CellSnapshot {
  stamp_ns: number;
  cycle: number;
  pose_estimate: Pose | null;
  pose_setpoint: Pose | null;
  cables: CableState[];
  magnets: MagnetState[];
  plates: Plate[];
  payload: PayloadState | null;
  safety: SafetyStatus | null;
  motion: MotionStatus | null;
  control: ControlFigures | null;
  teleop: TeleopStatus | null;
  io: IoStatus | null;
  simulated: boolean;
  pose_source?: PoseSource; // what pose_estimate is (the setpoint stands in without an estimate)
  calibration?: CalibrationStatus | null; // the guided manual calibration run by the gateway
  pacing?: Pacing | null; // the simulated drives' pacing (absent on real drives)
}

/** The guided manual calibration at the home stops (hmi.proto CalibrationStatus). */
export interface CalibrationStatus {
  active: boolean;
  step: string; // wait_home, release, ramp, settle, record, done, aborted
  progress: number; // [0, 1] of the step
  instruction: string;
  failure: string; // why the last run stopped ("" while running or after success)
  tensions: number[]; // [N] t_cal of the last successful run
  home_motor_angles: number[]; // [rad]
  file: string; // calibration file written ("" none)
  maintainer: string;
}

export interface CableGeometry {
  exit_point: Vector3 | null; // [m] base frame
  anchor: Vector3 | null; // [m] platform frame
  pulley_radius: number; // [m]
  pulley_axis: Vector3 | null;
  tension_min: number; // [N]
  tension_max: number; // [N]
}

export interface WorkspaceBounds {
  min: Vector3 | null;
  max: Vector3 | null;
}

export interface CameraInfo {
  stream_url: string;
  mount: Pose | null; // camera frame in the platform frame
  horizontal_fov: number; // [rad]
  width: number;
  height: number;
}

export interface CellGeometry {
  stamp_ns: number;
  cell_name: string;
  cables: CableGeometry[];
  frame_size: Vector3 | null;
  home_pose: Pose | null;
  workspace: WorkspaceBounds | null;
  camera: CameraInfo | null;
  magnet_count: number;
  platform_size: Vector3 | null;
  magnets?: MagnetGeometry[]; // where the magnets sit (empty from older gateways)
  stands?: StandGeometry[]; // the stands the plates rest on (empty from older gateways)
}

export interface StandGeometry {
  plate: string; // the plate that rests on it (cell file id)
  centre: Vector3 | null; // [m] box centre, base frame
  size: Vector3 | null; // [m] extent, from the floor to the plate's bottom face
}

export interface MagnetGeometry {
  index: number;
  position: Vector3 | null; // [m] magnet face centre, platform frame
  radius: number; // [m]
  capacity: number; // [kg]
}

export interface ProgramText {
  stamp_ns: number;
  name: string;
  text: string;
  builtin: boolean;
  builtin_names: string[];
  planned_path?: { position: Vector3 | null; line: number }[]; // planned by the gateway; empty if not
  planned_duration?: number; // [s]
}

export type PartEventKind =
  | "PART_EVENT_UNKNOWN"
  | "PART_EVENT_PICKED"
  | "PART_EVENT_PLACED"
  | "PART_EVENT_DROPPED"
  | "PART_EVENT_REJECTED";

export interface PartEvent {
  stamp_ns: number;
  kind: PartEventKind;
  plate_id: number;
  category: string;
  pose: Pose | null;
  measured_mass: number;
  program_name: string;
  program_line: number;
  operator_name: string;
  plate_name?: string;
}

export interface SessionState {
  stamp_ns: number;
  session_id: number;
  role: Role;
  user_name: string;
  authenticated: boolean;
  lease_held: boolean;
  lease_held_by_you: boolean;
  lease_holder: string;
}

// Client channels -------------------------------------------------------------------------------

export interface TeleopInput {
  twist: number[]; // [1] normalized [vx, vy, vz, wx, wy, wz], each in [-1, 1]
  dead_man: boolean;
  seq: number;
}

export interface MagnetCommand {
  index: number;
  on: boolean;
}

export type ProgramAction =
  | "PROGRAM_ACTION_LOAD_TEXT"
  | "PROGRAM_ACTION_LOAD_BUILTIN"
  | "PROGRAM_ACTION_START"
  | "PROGRAM_ACTION_PAUSE"
  | "PROGRAM_ACTION_RESUME"
  | "PROGRAM_ACTION_ABORT"
  | "PROGRAM_ACTION_HOME"
  | "PROGRAM_ACTION_MOVE_TO";

export interface ProgramCommand {
  action: ProgramAction;
  program_name?: string;
  program_text?: string;
  target?: Pose;
}

export interface SafetyCommand {
  action: "SAFETY_ACTION_ESTOP" | "SAFETY_ACTION_RESET";
}

export interface IoCommand {
  action: "IO_ACTION_WATER_JET" | "IO_ACTION_TOOL_AXIS";
  on: boolean;
}

export interface CalibrationCommand {
  action: "CALIBRATION_ACTION_START" | "CALIBRATION_ACTION_ABORT";
  torque?: number; // [N*m] START: pre-tension torque per motor (0 or absent: 1 N*m)
  home_confirmed?: boolean; // START: the platform rests on the home stops and the cell is clear
}

/** Topics of the gateway (hmi.proto header) and the schema of each. */
export const SERVER_TOPICS = {
  snapshot: "/cell/snapshot",
  geometry: "/cell/geometry",
  program: "/cell/program",
  parts: "/cell/parts",
  session: "/gateway/session",
} as const;

export const CLIENT_TOPICS = {
  teleop: { topic: "/operator/teleop", schemaName: "cdpr.hmi.TeleopInput" },
  magnets: { topic: "/operator/magnets", schemaName: "cdpr.hmi.MagnetCommand" },
  program: { topic: "/operator/program", schemaName: "cdpr.hmi.ProgramCommand" },
  safety: { topic: "/operator/safety", schemaName: "cdpr.hmi.SafetyCommand" },
  io: { topic: "/operator/io", schemaName: "cdpr.hmi.IoCommand" },
  calibration: { topic: "/operator/calibration", schemaName: "cdpr.hmi.CalibrationCommand" },
} as const;

export type ClientTopicKey = keyof typeof CLIENT_TOPICS;
