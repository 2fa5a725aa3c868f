// Smaller panels: status bar, safety (e-stop, state, causes, reset), magnets and cell I/O, the part
// traceability log, and the gateway's messages.
import type { AppState } from "../app_state";
import type { CalibrationCommand, IoCommand, MagnetCommand, SafetyCauseDetail, SafetyCommand, SafetyStatus } from "../model/messages";
import { calibrationText, categoryColour, motionLabel, partEventLabel, safetyLabel, stopCategoryLabel } from "../model/labels";
import { roleLabel } from "../model/roles";
import { colourCss } from "../model/tension";
import { h, operatorControl, setAttr, setData, setDisabled, setHidden, setText, setTitle } from "./dom";

// ---------------------------------------------------------------------------------------------

export class StatusBar {
  readonly element: HTMLElement;
  private readonly state: AppState;
  private readonly connection = h("span", { class: "pill", testid: "connection-state" }, "Not connected");
  private readonly connectionDetail = h("span", { class: "detail", testid: "connection-detail" });
  private readonly cell = h("span", { class: "cell-name", testid: "cell-name" }, "Cell");
  private readonly user = h("span", { testid: "user-name" }, "—");
  private readonly role = h("span", { class: "pill", testid: "role" }, "Unknown role");
  private readonly lease = h("span", { class: "pill", testid: "session-lease" }, "Control free");
  private readonly motion = h("span", { class: "pill", testid: "motion-state" }, "Motion state unknown");
  private readonly simulated = h("span", { class: "pill warn", testid: "simulated", hidden: true }, "SIMULATION");
  private readonly pacing = h("span", { class: "pill", testid: "pacing", hidden: true });
  private readonly age = h("span", { class: "pill", testid: "data-age", hidden: true });

  constructor(state: AppState) {
    this.state = state;
    this.element = h(
      "header",
      { class: "status-bar" },
      h("span", { class: "brand" }, "CDPR"),
      this.cell,
      this.simulated,
      this.pacing,
      this.connection,
      this.connectionDetail,
      h("span", { class: "spacer" }),
      this.motion,
      this.age,
      h("span", { class: "who" }, this.user),
      this.role,
      this.lease,
    );
    state.on("connection", () => this.render());
    state.on("session", () => this.render());
    state.on("geometry", () => this.render());
    state.on("snapshot", () => this.renderSnapshot());
    setInterval(() => this.renderAge(), 500);
    this.render();
  }

  private render(): void {
    const c = this.state.connection;
    const words: Record<string, [string, string]> = {
      idle: ["Not connected", "idle"],
      connecting: ["Connecting", "warn"],
      connected: ["Connected", "ok"],
      waiting: ["Connection lost", "alarm"],
      stopped: ["Disconnected", "idle"],
    };
    const [text, tone] = words[c.phase] ?? ["Unknown", "idle"];
    this.connection.textContent = text;
    this.connection.dataset.tone = tone;
    this.connection.dataset.phase = c.phase;
    this.connectionDetail.textContent = c.phase === "connected" ? "" : c.detail;
    const s = this.state.session;
    this.user.textContent = s ? s.user_name || "—" : "—";
    this.role.textContent = roleLabel(s?.role);
    this.role.dataset.role = s?.role ?? "";
    this.lease.textContent = s?.lease_held_by_you ? "You have control" : s?.lease_held ? `Control: ${s.lease_holder}` : "Control free";
    this.lease.dataset.tone = s?.lease_held_by_you ? "ok" : s?.lease_held ? "warn" : "idle";
    const g = this.state.geometry;
    this.cell.textContent = g?.cell_name ? `Cell ${g.cell_name.toUpperCase()}` : "Cell";
  }

  private renderSnapshot(): void {
    const s = this.state.snapshot;
    setHidden(this.simulated, !s?.simulated);
    // The simulated drive clock against the wall clock: below 1 while the machine or a service stalls.
    const pacing = s?.pacing;
    setHidden(this.pacing, !pacing || !(pacing.realtime_factor > 0));
    if (pacing && pacing.realtime_factor > 0) {
      setText(this.pacing, `Real time ×${pacing.realtime_factor.toFixed(2)} · longest stall ${pacing.longest_stall_ms.toFixed(0)} ms`);
      setTitle(
        this.pacing,
        `Simulated drives: drive time / wall time over the last 2 s; the cell waited out ${pacing.stalls} stalls, the longest ${pacing.longest_stall_ms.toFixed(1)} ms`,
      );
      setData(this.pacing, "tone", pacing.realtime_factor < 0.9 ? "warn" : "idle");
    }
    setText(this.motion, motionLabel(s?.motion?.state));
    setData(this.motion, "state", s?.motion?.state ?? "MOTION_STATE_UNKNOWN");
    setData(this.motion, "tone", s?.motion?.state === "MOTION_STATE_ERROR" ? "alarm" : s?.motion?.state === "MOTION_STATE_IDLE" ? "idle" : "ok");
  }

  private renderAge(): void {
    if (this.state.connection.phase !== "connected") {
      setHidden(this.age, true);
      return;
    }
    const ageS = this.state.snapshot ? (performance.now() - this.state.snapshotTimeMs) / 1000 : Infinity;
    setHidden(this.age, ageS < 1);
    setText(this.age, Number.isFinite(ageS) ? `No cell data for ${ageS.toFixed(0)} s` : "No cell data yet");
    setData(this.age, "tone", "alarm");
  }
}

// ---------------------------------------------------------------------------------------------

/** [ms] Without a snapshot for this long the safety state is shown as unknown. */
const STALE_AFTER_MS = 1500;

export class SafetyPanel {
  readonly element: HTMLElement;
  readonly estopButton: HTMLButtonElement;
  private readonly state: AppState;
  private readonly send: (command: SafetyCommand) => boolean;
  private readonly stateText = h("div", { class: "safety-state", testid: "safety-state" }, "Safety state unknown");
  private readonly category = h("div", { class: "safety-category", testid: "safety-category" });
  private readonly causes = h("ul", { class: "safety-causes", testid: "safety-causes" });
  private readonly resume = h("p", { class: "safety-resume", testid: "safety-resume" });
  private readonly resetButton: HTMLButtonElement;
  private readonly resetNote = h("p", { class: "note", testid: "safety-reset-note" });
  private readonly historyList = h("ol", { class: "safety-history", testid: "safety-history" });
  private readonly historyBox = h("details", { class: "safety-history-box", testid: "safety-history-box" }, h("summary", {}, "Recent stops"), this.historyList);
  /** The last stops seen by this page, newest first: when, which stop, the first cause. */
  private readonly history: { atMs: number; category: string; cause: string }[] = [];
  private lastStateKind = "";
  private readonly estopFeedback = h("div", { class: "estop-feedback", testid: "estop-feedback", role: "status" });

  constructor(state: AppState, send: (command: SafetyCommand) => boolean) {
    this.state = state;
    this.send = send;
    this.estopButton = h("button", { class: "estop", testid: "estop", type: "button", "aria-label": "Emergency stop" }, h("span", {}, "EMERGENCY"), h("span", {}, "STOP"));
    this.estopButton.addEventListener("pointerdown", (event) => {
      // Act on press, not on release: an e-stop must not wait for the click to complete.
      event.preventDefault();
      this.estop();
    });
    this.estopButton.addEventListener("keydown", (event) => {
      if (event.key === "Enter" || event.key === " ") {
        event.preventDefault();
        this.estop();
      }
    });
    this.resetButton = h("button", { type: "button", class: "reset", testid: "safety-reset" }, "Reset safety");
    this.resetButton.addEventListener("click", () => {
      if (this.send({ action: "SAFETY_ACTION_RESET" })) this.state.addNotice("info", "Safety reset requested");
      else this.state.addNotice("error", "Reset not sent: not connected");
    });
    this.element = h(
      "section",
      { class: "panel safety", testid: "safety-panel" },
      // Keeps the text of the first lines clear of the e-stop floating over the panel's corner.
      h("div", { class: "estop-space", "aria-hidden": "true" }),
      h("h2", {}, "Safety"),
      this.stateText,
      this.category,
      this.causes,
      this.resume,
      this.resetButton,
      this.resetNote,
      this.historyBox,
    );
    state.on("snapshot", () => this.render());
    state.on("session", () => this.render());
    state.on("connection", () => this.render());
    setInterval(() => this.render(), 500); // staleness
    this.render();
  }

  /** The feedback line under the e-stop (lives in the header with the button). */
  get feedback(): HTMLElement {
    return this.estopFeedback;
  }

  estop(): void {
    const sent = this.send({ action: "SAFETY_ACTION_ESTOP" });
    this.estopFeedback.textContent = sent
      ? "Emergency stop sent"
      : "Emergency stop NOT sent: no connection. Use the emergency stop on the cell.";
    this.estopFeedback.dataset.tone = sent ? "warn" : "alarm";
    this.state.addNotice(sent ? "warning" : "error", this.estopFeedback.textContent);
  }

  private render(): void {
    const connected = this.state.connection.phase === "connected";
    const fresh = this.state.snapshot !== null && performance.now() - this.state.snapshotTimeMs < STALE_AFTER_MS;
    const safety = connected && fresh ? this.state.snapshot?.safety : null;
    const label = safetyLabel(safety?.state);
    const text = !connected
      ? "No connection: safety state unknown"
      : !fresh
        ? "No recent data from the cell: safety state unknown"
        : label.text;
    setText(this.stateText, text);
    setData(this.stateText, "tone", safety ? label.tone : "alarm");
    setData(this.stateText, "state", safety?.state ?? "SAFETY_STATE_UNKNOWN");
    const category = stopCategoryLabel(safety?.stop_category);
    setText(this.category, category ? `Stop type: ${category}${safety?.latched ? " · latched" : ""}` : "");
    // Causes with the time each began (wall clock of this page: now minus the cause's drive-time age).
    const receivedMs = Date.now() - (performance.now() - this.state.snapshotTimeMs);
    const details = causeDetails(safety);
    const causesKey = details.map((d) => `${d.text}|${d.cycle}|${d.active}`).join("\n");
    if (this.causes.dataset.key !== causesKey) {
      this.causes.dataset.key = causesKey;
      this.causes.replaceChildren(
        ...(details.length
          ? details.map((d) =>
              h(
                "li",
                { class: d.active ? "cause active" : "cause cleared", testid: "safety-cause" },
                h("span", { class: "cause-text" }, d.text),
                h("span", { class: "cause-meta" }, causeMeta(d, receivedMs)),
              ),
            )
          : [h("li", { class: "none" }, "No active causes")]),
      );
    }
    this.recordHistory(safety, details, receivedMs);
    setText(this.resume, resumeText(safety, this.state.permissions.reset));
    const permissions = this.state.permissions;
    setDisabled(this.estopButton, !permissions.estop && this.state.session !== null);
    setTitle(this.estopButton, this.estopButton.disabled ? "The emergency stop needs a login with an access token" : "Emergency stop");
    const resetAllowed = safety?.reset_allowed ?? false;
    setHidden(this.resetButton, !permissions.reset);
    setDisabled(this.resetButton, !connected || !permissions.reset || !resetAllowed);
    const note = !permissions.reset
      ? "Only a maintainer can reset the safety system."
      : !resetAllowed && safety?.latched
        ? "Reset is possible once every cause has cleared."
        : "";
    setText(this.resetNote, note);
  }

  /** A stop begins when the state leaves OPERATIONAL; the page keeps the last five. */
  private recordHistory(safety: SafetyStatus | null | undefined, details: SafetyCauseDetail[], receivedMs: number): void {
    const kind = safety?.state ?? "";
    if (!kind) return;
    const stopped = kind === "SAFETY_STATE_STOPPING" || kind === "SAFETY_STATE_STOPPED";
    const wasRunning = this.lastStateKind === "" || this.lastStateKind === "SAFETY_STATE_OPERATIONAL";
    this.lastStateKind = kind;
    if (!stopped || !wasRunning || details.length === 0) return;
    const first = details[details.length - 1];
    this.history.unshift({
      atMs: receivedMs - first.age_s * 1000,
      category: stopCategoryLabel(safety?.stop_category) || "stop",
      cause: first.text,
    });
    this.history.length = Math.min(this.history.length, 5);
    this.historyList.replaceChildren(
      ...this.history.map((e) => h("li", {}, h("span", { class: "cause-meta" }, `${clockTime(e.atMs)} · ${e.category}`), h("span", {}, e.cause))),
    );
  }
}

/** The causes with their details (older gateways send the texts alone). */
function causeDetails(safety: SafetyStatus | null | undefined): SafetyCauseDetail[] {
  if (!safety) return [];
  if (safety.cause_details && safety.cause_details.length === safety.causes.length) return safety.cause_details;
  return safety.causes.map((text) => ({ text, category: safety.stop_category, age_s: 0, active: true, cycle: 0 }));
}

function clockTime(ms: number): string {
  return new Date(ms).toLocaleTimeString([], { hour: "2-digit", minute: "2-digit", second: "2-digit", hour12: false });
}

function causeMeta(d: SafetyCauseDetail, receivedMs: number): string {
  const category = d.category === "STOP_CATEGORY_0" ? "STO" : d.category === "STOP_CATEGORY_1" ? "SS1" : "";
  const since = d.age_s > 0 || d.cycle > 0 ? `since ${clockTime(receivedMs - d.age_s * 1000)}` : "";
  return [since, category, d.active ? "still present" : "cleared"].filter((x) => x).join(" · ");
}

/** What is needed before the operator may move again, and who may do it. */
function resumeText(safety: SafetyStatus | null | undefined, canReset: boolean): string {
  if (!safety || safety.state === "SAFETY_STATE_OPERATIONAL" || !safety.latched) return "";
  const who = canReset ? "you (maintainer) can reset" : "a maintainer resets";
  if (safety.state === "SAFETY_STATE_STOPPING") return `To resume: the cell brakes to rest first; then ${who} once every cause has cleared.`;
  const present = (safety.cause_details ?? []).some((d) => d.active);
  if (!safety.reset_allowed && present) return `To resume: the causes marked "still present" must clear, then ${who}.`;
  if (!safety.reset_allowed) return `To resume: wait until the stop has completed, then ${who}.`;
  return `To resume: every cause has cleared; ${who} with "Reset safety".`;
}

// ---------------------------------------------------------------------------------------------

/** Maintainer only: the guided manual calibration at the home stops (docs/design/calibration.md "Manual calibration"). */
export class CalibrationPanel {
  readonly element: HTMLElement;
  private readonly state: AppState;
  private readonly send: (command: CalibrationCommand) => boolean;
  private readonly startButton = h("button", { type: "button", testid: "calibration-start" }, "Manual calibration…");
  private readonly abortButton = h("button", { type: "button", testid: "calibration-abort" }, "Abort calibration");
  private readonly statusText = h("p", { class: "note", testid: "calibration-status", role: "status" });

  constructor(state: AppState, send: (command: CalibrationCommand) => boolean) {
    this.state = state;
    this.send = send;
    this.startButton.addEventListener("click", () => {
      const confirmed = window.confirm(
        "Manual calibration: the platform must rest on the home stops and nobody may be in the cell. " +
          "The drives let the platform down onto the stops and tension the cables with 1 N·m. Start?",
      );
      if (!confirmed) return;
      if (this.send({ action: "CALIBRATION_ACTION_START", torque: 1.0, home_confirmed: true })) {
        this.state.addNotice("info", "Manual calibration requested");
      }
    });
    this.abortButton.addEventListener("click", () => {
      if (this.send({ action: "CALIBRATION_ACTION_ABORT" })) this.state.addNotice("warning", "Manual calibration aborted");
    });
    this.element = h(
      "section",
      { class: "panel calibration", testid: "calibration-panel" },
      h("h2", {}, "Calibration"),
      this.statusText,
      this.startButton,
      this.abortButton,
    );
    state.on("snapshot", () => this.render());
    state.on("session", () => this.render());
    state.on("connection", () => this.render());
    this.render();
  }

  private render(): void {
    const maintainer = this.state.permissions.reset;
    setHidden(this.element, !maintainer);
    const connected = this.state.connection.phase === "connected";
    const status = this.state.snapshot?.calibration ?? null;
    const running = status?.active ?? false;
    setDisabled(this.startButton, !connected || running);
    setHidden(this.abortButton, !running);
    setText(this.statusText, calibrationText(status));
  }
}

// ---------------------------------------------------------------------------------------------

export class IoPanel {
  readonly element: HTMLElement;
  private readonly state: AppState;
  private readonly sendMagnet: (command: MagnetCommand) => boolean;
  private readonly sendIo: (command: IoCommand) => boolean;
  private readonly magnets = h("div", { class: "magnets", testid: "magnets" });
  private readonly io = h("div", { class: "io", testid: "io" });
  private readonly payload = h("div", { class: "payload", testid: "payload" }, "Payload: —");
  private magnetCount = -1;
  private ioBuilt = false;

  constructor(state: AppState, sendMagnet: (c: MagnetCommand) => boolean, sendIo: (c: IoCommand) => boolean) {
    this.state = state;
    this.sendMagnet = sendMagnet;
    this.sendIo = sendIo;
    this.element = h("section", { class: "panel io-panel", testid: "io-panel" }, h("h2", {}, "Tool"), this.payload, this.magnets, this.io);
    state.on("geometry", () => this.build());
    state.on("snapshot", () => this.render());
    this.build();
  }

  private build(): void {
    const count = this.state.geometry?.magnet_count ?? this.state.snapshot?.magnets.length ?? 0;
    if (count !== this.magnetCount) {
      this.magnetCount = count;
      const buttons = Array.from({ length: count }, (_, i) => {
        const b = operatorControl(h("button", { type: "button", class: "toggle", testid: `magnet-${i}`, "aria-pressed": "false" }, `Magnet ${i + 1}`));
        b.addEventListener("click", () => {
          const on = b.getAttribute("aria-pressed") !== "true";
          this.sendMagnet({ index: i, on });
        });
        return b;
      });
      this.magnets.replaceChildren(...(count ? [h("div", { class: "label" }, "Magnets"), ...buttons] : []));
    }
    // Water jet and tool axis: cells without magnets (ROWC).
    const showIo = count === 0 && this.state.geometry !== null;
    if (showIo && !this.ioBuilt) {
      this.ioBuilt = true;
      const jet = operatorControl(h("button", { type: "button", class: "toggle", testid: "io-water-jet", "aria-pressed": "false" }, "Water jet"));
      jet.addEventListener("click", () => this.sendIo({ action: "IO_ACTION_WATER_JET", on: jet.getAttribute("aria-pressed") !== "true" }));
      const tool = operatorControl(h("button", { type: "button", class: "toggle", testid: "io-tool-axis", "aria-pressed": "false" }, "Tool axis out"));
      tool.addEventListener("click", () => this.sendIo({ action: "IO_ACTION_TOOL_AXIS", on: tool.getAttribute("aria-pressed") !== "true" }));
      this.io.replaceChildren(h("div", { class: "label" }, "Cleaning"), jet, tool);
    } else if (!showIo && this.ioBuilt) {
      this.ioBuilt = false;
      this.io.replaceChildren();
    }
    this.render();
  }

  private render(): void {
    const s = this.state.snapshot;
    if (!s) return;
    if (s.magnets.length !== this.magnetCount && !this.state.geometry) this.build();
    for (const m of s.magnets) {
      const b = this.magnets.querySelector<HTMLButtonElement>(`[data-testid="magnet-${m.index}"]`);
      if (!b) continue;
      setAttr(b, "aria-pressed", String(m.on));
      setText(b, `Magnet ${m.index + 1}: ${m.on ? "ON" : "off"}${m.plate_attached ? ` · plate ${m.plate_id}` : ""}`);
    }
    const jet = this.io.querySelector<HTMLButtonElement>('[data-testid="io-water-jet"]');
    const tool = this.io.querySelector<HTMLButtonElement>('[data-testid="io-tool-axis"]');
    if (jet) {
      setAttr(jet, "aria-pressed", String(s.io?.water_jet_on ?? false));
      setText(jet, `Water jet: ${s.io?.water_jet_on ? "ON" : "off"}`);
    }
    if (tool) {
      setAttr(tool, "aria-pressed", String(s.io?.tool_axis_deployed ?? false));
      setText(tool, `Tool axis: ${s.io?.tool_axis_deployed ? "out" : "in"}`);
    }
    const p = s.payload;
    const text = p
      ? p.valid
        ? `Payload ${p.mass.toFixed(1)} kg · centre of mass (${fmt(p.centre_of_mass?.x)}, ${fmt(p.centre_of_mass?.y)}, ${fmt(p.centre_of_mass?.z)}) m${p.source ? ` · from ${p.source}` : ""}`
        : "Payload: estimating…"
      : "Payload: —";
    if (this.payload.textContent !== text) this.payload.textContent = text;
  }
}

function fmt(v: number | undefined): string {
  return (v ?? 0).toFixed(3);
}

// ---------------------------------------------------------------------------------------------

export class PartsTable {
  readonly element: HTMLElement;
  private readonly state: AppState;
  private readonly body = h("tbody", {});
  private readonly empty = h("p", { class: "note" }, "No part events yet.");
  private rendered = 0;

  constructor(state: AppState) {
    this.state = state;
    this.element = h(
      "section",
      { class: "panel parts", testid: "parts-panel" },
      h("h2", {}, "Part traceability"),
      this.empty,
      h(
        "div",
        { class: "table-scroll" },
        h(
          "table",
          { testid: "parts-table" },
          h("thead", {}, h("tr", {}, ...["Time", "Event", "Plate", "Category", "Measured mass", "Program", "Operator"].map((t) => h("th", {}, t)))),
          this.body,
        ),
      ),
    );
    state.on("parts", () => this.render());
  }

  private render(): void {
    const parts = this.state.parts;
    this.empty.hidden = parts.length > 0;
    if (parts.length < this.rendered) {
      this.body.replaceChildren();
      this.rendered = 0;
    }
    for (const event of parts.slice(this.rendered)) {
      const time = event.stamp_ns > 0 ? new Date(event.stamp_ns / 1e6).toLocaleTimeString() : "—";
      const swatch = h("span", { class: "swatch", style: `background:${colourCss(categoryColour(event.category))}` });
      const row = h(
        "tr",
        { "data-kind": event.kind },
        h("td", {}, time),
        h("td", {}, partEventLabel(event.kind)),
        h("td", {}, String(event.plate_id)),
        h("td", {}, swatch, event.category),
        h("td", {}, `${event.measured_mass.toFixed(1)} kg`),
        h("td", {}, event.program_name ? `${event.program_name}:${event.program_line}` : "—"),
        h("td", {}, event.operator_name || "—"),
      );
      this.body.prepend(row);
    }
    this.rendered = parts.length;
    while (this.body.childElementCount > 200) this.body.lastElementChild?.remove();
  }
}

// ---------------------------------------------------------------------------------------------

/** [ms] How long a message of the gateway stays on screen. */
const NOTICE_SHOWN_MS = 15_000;

export class NoticeLog {
  readonly element: HTMLElement;
  private readonly state: AppState;

  constructor(state: AppState) {
    this.state = state;
    this.element = h("div", { class: "notices", testid: "messages", role: "log", "aria-live": "polite" });
    state.on("notice", () => this.render());
    setInterval(() => this.render(), 1000);
  }

  private render(): void {
    const now = performance.now();
    const recent = this.state.notices.filter((n) => now - n.timeMs < NOTICE_SHOWN_MS).slice(-4);
    const key = recent.map((n) => `${n.level}${n.text}${n.count}`).join("\n");
    if (this.element.dataset.key === key) return;
    this.element.dataset.key = key;
    this.element.replaceChildren(
      ...recent.map((n) => h("div", { class: `notice ${n.level}` }, n.count > 1 ? `${n.text} (×${n.count})` : n.text)),
    );
  }
}
