// Joystick teleoperation: gamepad, two on-screen sticks (x/y, and z/yaw), keyboard, the hold-to-
// enable dead-man (button or Space), the speed scale; streams TeleopInput at ~30 Hz while the
// dead-man is held and sends dead_man = false once when it is let go.
import type { AppState } from "../app_state";
import {
  DEAD_MAN_KEY,
  KEY_BINDINGS,
  NO_AXES,
  TELEOP_PERIOD_MS,
  axesFromGamepad,
  axesFromKeys,
  combineAxes,
  makeTeleopInput,
  type OperatorAxes,
} from "../model/teleop";
import { h, operatorControl, setData, setText } from "./dom";
import { Joystick } from "./joystick";

export interface TeleopSender {
  (input: { twist: number[]; dead_man: boolean; seq: number }): boolean;
}

export class TeleopPanel {
  readonly element: HTMLElement;
  private readonly state: AppState;
  private readonly send: TeleopSender;
  private readonly planar = new Joystick({ testId: "joystick", label: "Move in the plane", xLabel: "x", yLabel: "y" });
  private readonly lift = new Joystick({ testId: "joystick-z", label: "Height and turn", xLabel: "turn", yLabel: "z" });
  private readonly deadManButton: HTMLButtonElement;
  private readonly speed: HTMLInputElement;
  private readonly speedValue: HTMLElement;
  private readonly leaseText: HTMLElement;
  private readonly output: HTMLElement;
  private readonly gamepadText: HTMLElement;
  private readonly note: HTMLElement;
  private readonly keys = new Set<string>();
  private deadManPointer = false;
  private deadManKey = false;
  private wasSending = false;
  private seq = 0;
  private enabled = false;

  constructor(state: AppState, send: TeleopSender) {
    this.state = state;
    this.send = send;
    this.deadManButton = operatorControl(
      h("button", { class: "deadman", testid: "deadman", type: "button", "aria-pressed": "false" }, "Hold to move (dead-man)"),
    );
    this.speed = operatorControl(h("input", { type: "range", min: "0", max: "100", step: "5", value: "25", testid: "speed" }));
    this.speedValue = h("span", { class: "value", testid: "speed-value" }, "25 %");
    this.leaseText = h("span", { testid: "lease-state" }, "Control free");
    this.output = h("code", { testid: "teleop-twist" }, "0 0 0 0 0 0");
    this.gamepadText = h("span", { testid: "gamepad-state" }, "no gamepad");
    this.note = h("p", { class: "note", testid: "teleop-note" });
    this.planar.element.dataset.operate = "";
    this.lift.element.dataset.operate = "";
    this.element = h(
      "section",
      { class: "panel teleop", testid: "teleop-panel" },
      h("h2", {}, "Manual control"),
      h("div", { class: "teleop-sticks" }, this.planar.element, this.lift.element),
      h("div", { class: "teleop-row" }, this.deadManButton),
      h("label", { class: "teleop-row" }, "Speed ", this.speed, this.speedValue),
      h("div", { class: "teleop-row small" }, "Control: ", this.leaseText),
      h("div", { class: "teleop-row small" }, "Sent: ", this.output, " · Gamepad: ", this.gamepadText),
      h(
        "p",
        { class: "hint" },
        "Hold the dead-man button, Space, or a gamepad shoulder button while moving. Keys: W A S D move, ↑ ↓ height, Q E or ← → turn.",
      ),
      this.note,
    );
    this.bindDeadMan();
    this.bindKeyboard();
    this.speed.addEventListener("input", () => {
      this.speedValue.textContent = `${this.speed.value} %`;
    });
    window.addEventListener("gamepadconnected", () => this.tick());
    window.addEventListener("gamepaddisconnected", () => this.tick());
    setInterval(() => this.tick(), TELEOP_PERIOD_MS);
    state.on("session", () => this.refresh());
    state.on("connection", () => this.refresh());
    state.on("snapshot", () => this.refreshLease());
    this.refresh();
  }

  /** Lets go of everything (window lost focus, page hidden, role changed). */
  releaseAll(): void {
    this.keys.clear();
    this.deadManPointer = false;
    this.deadManKey = false;
    this.planar.release();
    this.lift.release();
    this.deadManButton.classList.remove("held");
    this.deadManButton.setAttribute("aria-pressed", "false");
    this.tick();
  }

  private bindDeadMan(): void {
    const button = this.deadManButton;
    const press = (event: Event) => {
      event.preventDefault();
      if (!this.enabled) return;
      this.deadManPointer = true;
      button.classList.add("held");
      button.setAttribute("aria-pressed", "true");
      this.tick();
    };
    const release = () => {
      if (!this.deadManPointer) return;
      this.deadManPointer = false;
      button.classList.toggle("held", this.deadManKey);
      button.setAttribute("aria-pressed", String(this.deadManKey));
      this.tick();
    };
    button.addEventListener("pointerdown", press);
    button.addEventListener("pointerup", release);
    button.addEventListener("pointercancel", release);
    button.addEventListener("pointerleave", release);
    button.addEventListener("contextmenu", (event) => event.preventDefault());
    window.addEventListener("blur", () => this.releaseAll());
    document.addEventListener("visibilitychange", () => {
      if (document.hidden) this.releaseAll();
    });
  }

  private bindKeyboard(): void {
    const typing = (event: KeyboardEvent) => {
      const target = event.target as HTMLElement | null;
      return target !== null && (target.tagName === "TEXTAREA" || (target.tagName === "INPUT" && (target as HTMLInputElement).type !== "range"));
    };
    window.addEventListener("keydown", (event) => {
      if (typing(event) || !this.enabled) return;
      if (event.code === DEAD_MAN_KEY) {
        event.preventDefault();
        this.deadManKey = true;
        this.deadManButton.classList.add("held");
        this.deadManButton.setAttribute("aria-pressed", "true");
      } else if (KEY_BINDINGS[event.code]) {
        event.preventDefault();
        this.keys.add(event.code);
      } else {
        return;
      }
      this.tick();
    });
    window.addEventListener("keyup", (event) => {
      if (event.code === DEAD_MAN_KEY) {
        this.deadManKey = false;
        this.deadManButton.classList.toggle("held", this.deadManPointer);
        this.deadManButton.setAttribute("aria-pressed", String(this.deadManPointer));
      } else {
        this.keys.delete(event.code);
      }
      this.tick();
    });
  }

  private readGamepad(): { axes: OperatorAxes; deadMan: boolean; name: string } {
    const pads = typeof navigator.getGamepads === "function" ? navigator.getGamepads() : [];
    for (const pad of pads) {
      if (pad && pad.connected) {
        const mapped = axesFromGamepad(pad);
        return { ...mapped, name: pad.id };
      }
    }
    return { axes: { ...NO_AXES }, deadMan: false, name: "" };
  }

  private lastTick = 0;

  /** Runs every period and on every input change; sends at most once per period while held. */
  private tick(): void {
    const pad = this.readGamepad();
    setText(this.gamepadText, pad.name ? pad.name.slice(0, 40) : "no gamepad");
    const axes = combineAxes(
      { x: this.planar.x, y: this.planar.y, z: 0, yaw: 0 },
      { x: 0, y: 0, z: this.lift.y, yaw: -this.lift.x },
      axesFromKeys(this.keys),
      pad.axes,
    );
    // Someone else holds the lease: the gateway would refuse every message, so hold back.
    const session = this.state.session;
    const blocked = session !== null && session.lease_held && !session.lease_held_by_you;
    const deadMan = this.enabled && !blocked && (this.deadManPointer || this.deadManKey || pad.deadMan);
    const input = makeTeleopInput(axes, Number(this.speed.value) / 100, deadMan, this.seq + 1);
    setText(this.output, input.twist.map((v) => v.toFixed(2)).join(" "));
    this.element.classList.toggle("sending", deadMan);
    const now = performance.now();
    if (deadMan) {
      if (!this.wasSending || now - this.lastTick >= TELEOP_PERIOD_MS - 5) {
        this.lastTick = now;
        this.seq = input.seq;
        this.send(input);
      }
      this.wasSending = true;
    } else if (this.wasSending) {
      // Let go: one explicit release (the gateway also times the lease out after 250 ms).
      this.seq = input.seq;
      this.send(input);
      this.wasSending = false;
    }
  }

  private refresh(): void {
    const connected = this.state.connection.phase === "connected";
    const operate = this.state.permissions.operate;
    this.enabled = connected && operate;
    this.deadManButton.disabled = !this.enabled;
    this.speed.disabled = !this.enabled;
    this.planar.setDisabled(!this.enabled);
    this.lift.setDisabled(!this.enabled);
    if (!this.enabled) {
      this.releaseAll();
    }
    this.note.textContent = !connected
      ? "Not connected to the cell."
      : !operate
        ? "Read only: manual control needs an operator or maintainer login."
        : "";
    this.refreshLease();
  }

  private refreshLease(): void {
    const session = this.state.session;
    let text = "Control free";
    let tone = "idle";
    if (session?.lease_held_by_you) {
      text = "You have control";
      tone = "ok";
    } else if (session?.lease_held) {
      text = `Control held by ${session.lease_holder || "another operator"}`;
      tone = "warn";
    } else if (!session && this.state.snapshot?.teleop?.lease_held) {
      // Only without a session of our own: /gateway/session follows every lease change at once,
      // the snapshot's lease lags it by up to a snapshot period.
      text = `Control held by ${this.state.snapshot.teleop.lease_holder || "another operator"}`;
      tone = "warn";
    }
    setText(this.leaseText, text);
    setData(this.leaseText, "tone", tone);
  }
}
