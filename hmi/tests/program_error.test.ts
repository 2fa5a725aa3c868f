import { describe, expect, test } from "vitest";

import { formatProgramError, parseProgramError, programErrorFromStatus } from "../src/model/program_error";

describe("G-code error display", () => {
  test('parses "FILE:LINE:COL: message"', () => {
    expect(parseProgramError("romp-pick-place.ngc:12:5: unknown word Q")).toEqual({
      file: "romp-pick-place.ngc",
      line: 12,
      column: 5,
      message: "unknown word Q",
    });
  });

  test("shows line L:C: message", () => {
    expect(formatProgramError(parseProgramError("prog.ngc:3:17: feed F must be > 0"))).toBe("line 3:17: feed F must be > 0");
  });

  test("file names with colons and messages with numbers", () => {
    const view = parseProgramError("C:\\programs\\a.ngc:40:2: target 1:2:3 is outside the workspace");
    expect(view.file).toBe("C:\\programs\\a.ngc");
    expect(view.line).toBe(40);
    expect(view.column).toBe(2);
    expect(view.message).toBe("target 1:2:3 is outside the workspace");
  });

  test("without a file name", () => {
    expect(parseProgramError("7:1: G2 needs I or J")).toMatchObject({ file: "", line: 7, column: 1, message: "G2 needs I or J" });
  });

  test("text without a position is only a message", () => {
    const view = parseProgramError("program too large");
    expect(view).toEqual({ file: "", line: 0, column: 0, message: "program too large" });
    expect(formatProgramError(view)).toBe("program too large");
  });

  test("MotionStatus.error: numbers win, a located text gives the message", () => {
    expect(formatProgramError(programErrorFromStatus({ line: 4, column: 9, text: "edited.ngc:4:9: unknown G code G7" }))).toBe(
      "line 4:9: unknown G code G7",
    );
    expect(formatProgramError(programErrorFromStatus({ line: 4, column: 9, text: "unknown G code G7" }))).toBe("line 4:9: unknown G code G7");
    expect(formatProgramError(programErrorFromStatus({ line: 0, column: 0, text: "a.ngc:2:3: bad" }))).toBe("line 2:3: bad");
  });
});
