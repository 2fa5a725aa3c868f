// G-code errors for the program panel: the interpreter writes "FILE:LINE:COL: message"
// (services/core GcodeError::to_string); MotionStatus.error carries line and column as numbers and
// may repeat them in its text. The panel shows "line L:C: message" and highlights line L.

export interface ProgramErrorView {
  file: string; // "" when unknown
  line: number; // 1-based, 0 = no position
  column: number; // 1-based, 0 = no position
  message: string;
}

const LOCATED = /^(?:(.*?):)??(\d+):(\d+):\s?([\s\S]*)$/;

/** Parses "FILE:LINE:COL: message" (or "LINE:COL: message"); other text is a message without position. */
export function parseProgramError(text: string): ProgramErrorView {
  const trimmed = text.trim();
  const match = LOCATED.exec(trimmed);
  if (!match) {
    return { file: "", line: 0, column: 0, message: trimmed };
  }
  return {
    file: match[1] ?? "",
    line: Number(match[2]),
    column: Number(match[3]),
    message: match[4].trim(),
  };
}

/** From MotionStatus.error: the numeric line/column win; a located text gives the message. */
export function programErrorFromStatus(error: { line: number; column: number; text: string }): ProgramErrorView {
  const parsed = parseProgramError(error.text ?? "");
  if (error.line > 0) {
    return { file: parsed.file, line: error.line, column: error.column, message: parsed.message };
  }
  return parsed;
}

/** "line 12:5: unknown word Q" — or only the message when the error has no position. */
export function formatProgramError(view: ProgramErrorView): string {
  if (view.line <= 0) {
    return view.message;
  }
  return `line ${view.line}:${view.column}: ${view.message}`;
}
