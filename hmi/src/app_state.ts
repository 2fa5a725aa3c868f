// Latest data of the cell as the HMI knows it, with change notification. Views read from here;
// only main.ts writes (from the gateway connection).
import type { ConnectionInfo } from "./connection/gateway_connection";
import type { CellGeometry, CellSnapshot, PartEvent, ProgramText, SessionState } from "./model/messages";
import { permissionsFor, type Permissions } from "./model/roles";

export type StateEvent = "connection" | "snapshot" | "geometry" | "program" | "parts" | "session" | "notice";

export interface Notice {
  level: "info" | "warning" | "error";
  text: string;
  timeMs: number; // performance.now() of the latest repetition
  count: number; // repetitions in a row
}

export class AppState {
  connection: ConnectionInfo = { phase: "idle", detail: "Not connected", attempt: 0, serverName: "" };
  snapshot: CellSnapshot | null = null;
  snapshotTimeMs = 0; // performance.now() of the latest snapshot
  geometry: CellGeometry | null = null;
  program: ProgramText | null = null;
  parts: PartEvent[] = []; // newest last, bounded
  session: SessionState | null = null;
  notices: Notice[] = [];
  readonly hasToken: boolean;

  private readonly listeners = new Map<StateEvent, Set<() => void>>();
  static readonly MAX_PARTS = 500;
  static readonly MAX_NOTICES = 50;

  constructor(hasToken: boolean) {
    this.hasToken = hasToken;
  }

  get permissions(): Permissions {
    if (!this.session) {
      // Before /gateway/session arrives: e-stop when we connected with a token, nothing else.
      return { estop: this.hasToken, operate: false, reset: false };
    }
    return permissionsFor(this.session);
  }

  on(event: StateEvent, listener: () => void): void {
    let set = this.listeners.get(event);
    if (!set) {
      set = new Set();
      this.listeners.set(event, set);
    }
    set.add(listener);
  }

  emit(event: StateEvent): void {
    for (const listener of this.listeners.get(event) ?? []) {
      try {
        listener();
      } catch (error) {
        console.error(`listener of ${event} failed`, error);
      }
    }
  }

  addPart(event: PartEvent): void {
    this.parts.push(event);
    if (this.parts.length > AppState.MAX_PARTS) {
      this.parts.splice(0, this.parts.length - AppState.MAX_PARTS);
    }
    this.emit("parts");
  }

  addNotice(level: Notice["level"], text: string): void {
    const last = this.notices[this.notices.length - 1];
    if (last && last.text === text && last.level === level) {
      // A refusal repeated at the teleop rate shows once, with a count.
      last.count += 1;
      last.timeMs = performance.now();
      this.emit("notice");
      return;
    }
    this.notices.push({ level, text, timeMs: performance.now(), count: 1 });
    if (this.notices.length > AppState.MAX_NOTICES) {
      this.notices.splice(0, this.notices.length - AppState.MAX_NOTICES);
    }
    this.emit("notice");
  }
}
