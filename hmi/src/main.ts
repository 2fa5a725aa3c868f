// HMI entry point: login, layout, the gateway connection, and the wiring between data and views.
import "./style.css";

import { AppState } from "./app_state";
import { GatewayConnection } from "./connection/gateway_connection";
import { currentSession, login, urlWithoutToken } from "./connection/session";
import { gatewayUrl, tokenFromSearch } from "./connection/url";
import { gcodePath } from "./model/gcode_path";
import type {
  CellGeometry,
  CellSnapshot,
  ClientTopicKey,
  PartEvent,
  ProgramText,
  SessionState,
} from "./model/messages";
import { SERVER_TOPICS } from "./model/messages";
import { OnboardCameraView } from "./view/camera_view";
import { CellScene } from "./view/cell_scene";
import { h } from "./view/dom";
import { CalibrationPanel, IoPanel, NoticeLog, PartsTable, SafetyPanel, StatusBar } from "./view/panels";
import { PlotsPanel } from "./view/plots";
import { ProgramPanel } from "./view/program_panel";
import { TeleopPanel } from "./view/teleop_panel";

/**
 * [Hz] The views take the newest snapshot at most this often. Snapshots come at the gateway rate
 * (50 Hz); on a busy page (the 3D twin rendered in software on a panel PC, a loaded machine) the
 * surplus ones are dropped instead of queueing behind the teleop stream, the dead-man and the
 * e-stop on the one main thread.
 */
const SNAPSHOT_VIEW_HZ = 20;

/**
 * Runs the HMI. `authenticated`: a login session (cookie) or `token` identifies us; `token` is
 * only kept (in memory, for the WebSocket URL) when the page's server has no session API.
 */
function start(authenticated: boolean, token: string | null): void {
  const state = new AppState(authenticated);
  const root = document.getElementById("app")!;
  root.replaceChildren();
  let snapshotViewPending = false;
  let lastSnapshotView = -Infinity;
  const showSnapshot = () => {
    snapshotViewPending = false;
    lastSnapshotView = performance.now();
    state.emit("snapshot");
  };

  const connection = new GatewayConnection({
    url: () => gatewayUrl(window.location, token), // no token in the URL with a session cookie
    onInfo: (info) => {
      state.connection = info;
      if (info.phase !== "connected") {
        state.session = null;
        state.emit("session");
      }
      state.emit("connection");
    },
    onMessage: (topic, message, receiveTimeMs) => {
      switch (topic) {
        case SERVER_TOPICS.snapshot:
          state.snapshot = message as CellSnapshot;
          state.snapshotTimeMs = receiveTimeMs;
          if (!snapshotViewPending) {
            snapshotViewPending = true;
            setTimeout(showSnapshot, Math.max(0, lastSnapshotView + 1000 / SNAPSHOT_VIEW_HZ - performance.now()));
          }
          break;
        case SERVER_TOPICS.geometry:
          state.geometry = message as CellGeometry;
          state.emit("geometry");
          break;
        case SERVER_TOPICS.program:
          state.program = message as ProgramText;
          state.emit("program");
          break;
        case SERVER_TOPICS.parts:
          state.addPart(message as PartEvent);
          break;
        case SERVER_TOPICS.session:
          state.session = message as SessionState;
          state.emit("session");
          break;
        default:
          break;
      }
    },
    onStatus: (level, text) => {
      state.addNotice(level, text);
      if (level === "error") programPanel.showErrorText(text.replace(/^[^:]*refused[^:]*:\s*/i, ""));
    },
  });

  const publish = (key: ClientTopicKey, value: object): boolean => {
    try {
      return connection.publish(key, value);
    } catch (error) {
      state.addNotice("error", `Not sent: ${String(error)}`);
      return false;
    }
  };
  const command = (key: ClientTopicKey, what: string) => (value: object) => {
    const sent = publish(key, value);
    if (!sent) state.addNotice("error", `${what} not sent: not connected, or not allowed for this login`);
    return sent;
  };

  // Layout ----------------------------------------------------------------------------------
  const status = new StatusBar(state);
  const safety = new SafetyPanel(state, command("safety", "Safety command"));
  const sceneHost = h("div", { class: "scene-host", testid: "scene" });
  const cameraHost = h("div", { class: "camera-host", testid: "camera-view" });
  const teleop = new TeleopPanel(state, (input) => publish("teleop", input));
  const programPanel = new ProgramPanel(state, command("program", "Program command"));
  const io = new IoPanel(state, command("magnets", "Magnet command"), command("io", "I/O command"));
  const calibration = new CalibrationPanel(state, command("calibration", "Calibration command"));
  const plots = new PlotsPanel();
  const parts = new PartsTable(state);
  const notices = new NoticeLog(state);
  const readOnlyNote = h(
    "div",
    { class: "read-only-note", testid: "read-only-note", hidden: true },
    "Read only: you are logged in as a viewer. You can watch the cell and use the emergency stop.",
  );
  const legend = h(
    "div",
    { class: "legend" },
    h("span", { class: "key ok" }, "tension in range"),
    h("span", { class: "key near" }, "near a limit"),
    h("span", { class: "key limit" }, "at or past a limit"),
    h("span", { class: "key magnet" }, "magnet on"),
    h("span", { class: "key path" }, "planned path"),
    h("span", { class: "key com" }, "centre of mass"),
  );
  const resetView = h("button", { type: "button", class: "small-button", testid: "scene-reset-view" }, "Reset view");

  root.append(
    status.element,
    h("div", { class: "estop-dock" }, safety.estopButton, safety.feedback),
    h(
      "main",
      { class: "layout" },
      h("section", { class: "scene-area" }, sceneHost, legend, resetView, readOnlyNote),
      h(
        "aside",
        { class: "side" },
        safety.element,
        h("section", { class: "panel camera" }, h("h2", {}, "Onboard camera"), cameraHost),
        teleop.element,
        io.element,
        calibration.element,
      ),
      h(
        "section",
        { class: "bottom" },
        programPanel.element,
        plots.element,
        h("div", { class: "bottom-column" }, plots.payloadElement, parts.element),
      ),
    ),
    notices.element,
  );

  const scene = new CellScene(sceneHost);
  const camera = new OnboardCameraView(cameraHost, scene);
  scene.onRendered = () => camera.update();
  resetView.addEventListener("click", () => scene.frameCell());

  // Data to views ---------------------------------------------------------------------------
  state.on("geometry", () => {
    if (!state.geometry) return;
    scene.setGeometry(state.geometry);
    camera.setGeometry(state.geometry);
  });
  state.on("snapshot", () => {
    const snapshot = state.snapshot;
    if (!snapshot) return;
    scene.setSnapshot(snapshot);
    camera.setSnapshot(snapshot);
    plots.push(snapshot);
  });
  programPanel.onProgramText = (text) => {
    try {
      scene.setProgramPath(gcodePath(text));
    } catch {
      scene.setProgramPath([]);
    }
  };
  // The gateway's planned path of the loaded program replaces the local G-code preview.
  state.on("program", () => {
    const planned = state.program?.planned_path ?? [];
    if (planned.length >= 2) {
      scene.setProgramPath(
        planned.filter((p) => p.position !== null).map((p) => ({ x: p.position!.x, y: p.position!.y, z: p.position!.z, line: p.line, rapid: false })),
      );
    }
  });

  // Roles -----------------------------------------------------------------------------------
  const applyPermissions = () => {
    const permissions = state.permissions;
    const connected = state.connection.phase === "connected";
    const readOnly = state.session !== null && !permissions.operate;
    document.body.classList.toggle("read-only", readOnly);
    readOnlyNote.hidden = !readOnly;
    for (const node of document.querySelectorAll<HTMLElement>("[data-operate]")) {
      if (node instanceof HTMLButtonElement || node instanceof HTMLInputElement || node instanceof HTMLSelectElement) {
        node.disabled = !(permissions.operate && connected);
        node.title = node.disabled ? (connected ? "Needs an operator or maintainer login" : "Not connected") : "";
      }
    }
    const editor = document.querySelector<HTMLTextAreaElement>('[data-testid="program-editor"]');
    if (editor) editor.readOnly = readOnly;
    const wanted: ClientTopicKey[] = permissions.operate ? ["teleop", "magnets", "program", "io"] : [];
    connection.setWantedChannels(wanted);
  };
  state.on("session", applyPermissions);
  state.on("connection", applyPermissions);
  state.on("geometry", applyPermissions); // I/O buttons are built from the geometry
  applyPermissions();
  void io;
  void teleop;

  connection.start();
  (window as unknown as { cdprHmi: unknown }).cdprHmi = { state, connection, scene };
}

function showLogin(message = ""): void {
  const root = document.getElementById("app")!;
  const input = h("input", { type: "password", testid: "login-token", autocomplete: "current-password", placeholder: "Access token", "aria-label": "Access token" });
  const connect = h("button", { type: "submit", testid: "login-submit", class: "good" }, "Connect");
  const anonymous = h("button", { type: "button", testid: "login-anonymous" }, "Watch without a token");
  const form = h(
    "form",
    { class: "login", testid: "login" },
    h("h1", {}, "CDPR cell"),
    h("p", {}, "Enter your access token to connect to the cell. Your administrator gives you one; it is not stored by this page."),
    h("p", { class: "login-error", testid: "login-error", hidden: message === "" }, message),
    input,
    h("div", { class: "toolbar" }, connect, anonymous),
  );
  form.addEventListener("submit", (event) => {
    event.preventDefault();
    const token = input.value.trim();
    if (token) void startWithToken(token);
  });
  anonymous.addEventListener("click", () => start(false, null));
  root.replaceChildren(form);
  input.focus();
}

/** Exchanges the token for a session cookie and starts; shows the login again when refused. */
async function startWithToken(token: string): Promise<void> {
  const result = await login(token);
  if (result.kind === "session") {
    start(true, null);
  } else if (result.kind === "unsupported") {
    start(true, token); // another gateway (?gateway=): the token goes in the WebSocket URL
  } else {
    const why =
      result.status === 429
        ? "Too many wrong tokens from this computer: wait a minute and try again."
        : result.status === 403
          ? `This page may not log in to the gateway (${result.reason}).`
          : "The access token was not accepted.";
    showLogin(why);
  }
}

async function boot(): Promise<void> {
  const initialToken = tokenFromSearch(window.location.search);
  if (initialToken) {
    // Take the token once and remove it from the address bar (history, bookmarks, screenshots).
    window.history.replaceState(window.history.state, "", urlWithoutToken(window.location.href));
    await startWithToken(initialToken);
    return;
  }
  if (await currentSession()) {
    start(true, null); // a reload: the session cookie still holds
    return;
  }
  if (new URLSearchParams(window.location.search).has("anonymous")) {
    start(false, null);
  } else {
    showLogin();
  }
}

void boot();
