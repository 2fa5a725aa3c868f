// Program panel: built-in programs, G-code files, a line-numbered editor with the running line and
// the error line highlighted, the error as "line L:C: message", and start / pause / resume /
// abort / home.
import type { AppState } from "../app_state";
import type { ProgramCommand } from "../model/messages";
import { formatProgramError, parseProgramError, programErrorFromStatus, type ProgramErrorView } from "../model/program_error";
import { formatWorkOffset } from "../model/work_offset";
import { h, operatorControl, setHidden, setText } from "./dom";

export const BUILTIN_PROGRAMS = ["romp-test-trajectory", "rowc-test-line", "rowc-cleaning", "romp-pick-place"];
const LINE_HEIGHT = 18; // [px] of the editor (style.css .editor)

export class ProgramPanel {
  readonly element: HTMLElement;
  private readonly state: AppState;
  private readonly send: (command: ProgramCommand) => boolean;
  private readonly builtinSelect: HTMLSelectElement;
  private readonly fileInput: HTMLInputElement;
  private readonly editor: HTMLTextAreaElement;
  private readonly gutter: HTMLElement;
  private readonly highlights: HTMLElement;
  private readonly errorBox: HTMLElement;
  private readonly statusLine: HTMLElement;
  private readonly nameLabel: HTMLElement;
  private readonly buttons: Record<string, HTMLButtonElement> = {};
  private programName = "";
  private dirty = false; // edited since the last text from the cell
  private localError: ProgramErrorView | null = null;
  private runningLine = 0;
  /** Called when the editor's program changes (for the planned-path preview). */
  onProgramText: ((text: string) => void) | null = null;

  constructor(state: AppState, send: (command: ProgramCommand) => boolean) {
    this.state = state;
    this.send = send;
    this.builtinSelect = operatorControl(h("select", { testid: "program-builtin-select", "aria-label": "Built-in program" }));
    this.fileInput = operatorControl(h("input", { type: "file", accept: ".ngc,.nc,.gcode,.tap,.txt", testid: "program-file" }));
    this.editor = h("textarea", { class: "editor-text", testid: "program-editor", spellcheck: "false", wrap: "off", "aria-label": "G-code" });
    this.gutter = h("div", { class: "editor-gutter", "aria-hidden": "true" });
    this.highlights = h("div", { class: "editor-highlights", "aria-hidden": "true" });
    this.errorBox = h("div", { class: "program-error", testid: "program-error", role: "alert", hidden: true });
    this.statusLine = h("div", { class: "program-status", testid: "program-status" }, "No program");
    this.nameLabel = h("span", { class: "program-name", testid: "program-name" }, "—");

    const button = (key: string, label: string, action: () => void, cls = "") => {
      const b = operatorControl(h("button", { type: "button", testid: `program-${key}`, class: cls }, label));
      b.addEventListener("click", action);
      this.buttons[key] = b;
      return b;
    };
    this.element = h(
      "section",
      { class: "panel program", testid: "program-panel" },
      h("h2", {}, "Program ", this.nameLabel),
      h(
        "div",
        { class: "toolbar" },
        this.builtinSelect,
        button("load-builtin", "Load built-in", () => this.loadBuiltin()),
        h("label", { class: "file-button", testid: "program-file-button" }, "Open file…", this.fileInput),
        button("send", "Send edited", () => this.sendText()),
      ),
      h("div", { class: "editor" }, this.gutter, h("div", { class: "editor-body" }, this.highlights, this.editor)),
      this.errorBox,
      h(
        "div",
        { class: "toolbar" },
        button("start", "Start", () => this.command("PROGRAM_ACTION_START"), "good"),
        button("pause", "Pause", () => this.command("PROGRAM_ACTION_PAUSE")),
        button("resume", "Resume", () => this.command("PROGRAM_ACTION_RESUME")),
        button("abort", "Abort", () => this.command("PROGRAM_ACTION_ABORT"), "bad"),
        button("home", "Home", () => this.command("PROGRAM_ACTION_HOME")),
      ),
      this.statusLine,
    );
    this.setBuiltins(BUILTIN_PROGRAMS);
    this.editor.addEventListener("input", () => {
      this.dirty = true;
      this.localError = null;
      this.renderEditor();
      this.onProgramText?.(this.editor.value);
    });
    this.editor.addEventListener("scroll", () => this.syncScroll());
    this.errorBox.addEventListener("click", () => this.gotoError());
    this.fileInput.addEventListener("change", () => void this.loadFile());
    state.on("program", () => this.onCellProgram());
    state.on("snapshot", () => this.onSnapshot());
    this.renderEditor();
  }

  /** Shows an error that came as text (e.g. a gateway refusal "FILE:LINE:COL: message"). */
  showErrorText(text: string): boolean {
    const view = parseProgramError(text);
    if (view.line <= 0) return false;
    this.localError = view;
    this.renderError();
    this.renderEditor();
    return true;
  }

  private setBuiltins(names: string[]): void {
    const current = this.builtinSelect.value;
    this.builtinSelect.replaceChildren(...names.map((name) => h("option", { value: name }, name)));
    if (names.includes(current)) this.builtinSelect.value = current;
  }

  private command(action: ProgramCommand["action"]): void {
    this.localError = null;
    this.send({ action });
  }

  private loadBuiltin(): void {
    const name = this.builtinSelect.value;
    if (!name) return;
    this.localError = null;
    this.dirty = false;
    this.send({ action: "PROGRAM_ACTION_LOAD_BUILTIN", program_name: name });
  }

  private sendText(): void {
    const text = this.editor.value;
    if (new TextEncoder().encode(text).length > 1024 * 1024) {
      this.localError = { file: "", line: 0, column: 0, message: "The program is larger than 1 MiB and cannot be sent." };
      this.renderError();
      return;
    }
    this.localError = null;
    this.send({ action: "PROGRAM_ACTION_LOAD_TEXT", program_name: this.programName || "edited.ngc", program_text: text });
    this.dirty = false;
  }

  private async loadFile(): Promise<void> {
    const file = this.fileInput.files?.[0];
    if (!file) return;
    const text = await file.text();
    this.programName = file.name;
    this.nameLabel.textContent = file.name;
    this.editor.value = text;
    this.dirty = true;
    this.localError = null;
    this.fileInput.value = "";
    this.renderEditor();
    this.onProgramText?.(text);
    this.sendText();
  }

  private onCellProgram(): void {
    const program = this.state.program;
    if (!program) return;
    if (program.builtin_names.length > 0) {
      this.setBuiltins(program.builtin_names);
    }
    this.programName = program.name;
    this.nameLabel.textContent = program.name || "—";
    // The cell's program replaces the editor unless the operator is editing something else.
    if (!this.dirty || this.editor.value === program.text) {
      this.editor.value = program.text;
      this.dirty = false;
      this.renderEditor();
      this.onProgramText?.(program.text);
    }
  }

  private onSnapshot(): void {
    const motion = this.state.snapshot?.motion;
    const line = motion?.running_line ?? 0;
    const busy = motion?.state === "MOTION_STATE_RUNNING" || motion?.state === "MOTION_STATE_HOMING" || motion?.state === "MOTION_STATE_MOVING_TO";
    const offsetText = formatWorkOffset(motion?.work_offset);
    this.buttons.pause.classList.toggle("hint-active", motion?.state === "MOTION_STATE_RUNNING");
    this.buttons.resume.classList.toggle("hint-active", motion?.state === "MOTION_STATE_PAUSED");
    setText(
      this.statusLine,
      motion
        ? `${motion.program_name || "no program"} · ${busy || motion.state === "MOTION_STATE_PAUSED" ? `line ${line} · ` : ""}${offsetText ? `${offsetText} · ` : ""}${Math.round((motion.progress ?? 0) * 100)} % done`
        : "No program",
    );
    if (line !== this.runningLine) {
      this.runningLine = line;
      this.renderEditor();
      if (line > 0 && !this.dirty) this.scrollToLine(line);
    }
    this.renderError();
  }

  private currentError(): ProgramErrorView | null {
    if (this.localError) return this.localError;
    const error = this.state.snapshot?.motion?.error;
    if (error && (error.text || error.line > 0)) return programErrorFromStatus(error);
    return null;
  }

  private renderError(): void {
    const error = this.currentError();
    const text = error ? formatProgramError(error) : "";
    setText(this.errorBox, text);
    setHidden(this.errorBox, !error);
    const errorLine = error && error.line > 0 ? error.line : 0;
    if (Number(this.errorBox.dataset.line ?? 0) !== errorLine) {
      this.errorBox.dataset.line = String(errorLine);
      this.renderEditor();
    }
  }

  private gotoError(): void {
    const error = this.currentError();
    if (!error || error.line <= 0) return;
    const lines = this.editor.value.split("\n");
    let offset = 0;
    for (let i = 0; i < error.line - 1 && i < lines.length; ++i) offset += lines[i].length + 1;
    offset += Math.max(0, error.column - 1);
    this.editor.focus();
    this.editor.setSelectionRange(offset, offset + 1);
    this.scrollToLine(error.line);
  }

  private scrollToLine(line: number): void {
    const top = (line - 1) * LINE_HEIGHT;
    const view = this.editor.clientHeight;
    if (top < this.editor.scrollTop || top > this.editor.scrollTop + view - 2 * LINE_HEIGHT) {
      this.editor.scrollTop = Math.max(0, top - view / 3);
    }
    this.syncScroll();
  }

  private renderEditor(): void {
    const count = Math.max(1, this.editor.value.split("\n").length);
    if (this.gutter.childElementCount !== count) {
      const numbers: HTMLElement[] = [];
      for (let i = 1; i <= count; ++i) numbers.push(h("div", {}, String(i)));
      this.gutter.replaceChildren(...numbers);
    }
    const marks: HTMLElement[] = [];
    if (this.runningLine > 0) {
      marks.push(h("div", { class: "mark running", testid: "program-running-line", "data-line": this.runningLine, style: `top:${(this.runningLine - 1) * LINE_HEIGHT}px` }));
    }
    const error = this.currentError();
    if (error && error.line > 0) {
      marks.push(h("div", { class: "mark error", testid: "program-error-line", "data-line": error.line, style: `top:${(error.line - 1) * LINE_HEIGHT}px` }));
    }
    this.highlights.replaceChildren(...marks);
    for (const [i, node] of Array.from(this.gutter.children).entries()) {
      node.className = i + 1 === this.runningLine ? "running" : error && i + 1 === error.line ? "error" : "";
    }
    this.syncScroll();
  }

  private syncScroll(): void {
    this.gutter.style.transform = `translateY(${-this.editor.scrollTop}px)`;
    this.highlights.style.transform = `translateY(${-this.editor.scrollTop}px)`;
  }
}
