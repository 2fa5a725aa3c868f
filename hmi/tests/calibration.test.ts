// The maintainer's text of the manual calibration status (CellSnapshot.calibration).
import { describe, expect, test } from "vitest";

import { calibrationText } from "../src/model/labels";
import type { CalibrationStatus } from "../src/model/messages";

const base: CalibrationStatus = {
  active: false,
  step: "",
  progress: 0,
  instruction: "",
  failure: "",
  tensions: [],
  home_motor_angles: [],
  file: "",
  maintainer: "max",
};

describe("calibration status text", () => {
  test("before any run", () => {
    expect(calibrationText(null)).toBe("No manual calibration run yet.");
    expect(calibrationText(base)).toBe("No manual calibration run yet.");
  });
  test("while running: the step's instruction and progress", () => {
    const text = calibrationText({ ...base, active: true, step: "ramp", progress: 0.42, instruction: "Tensioning the cables" });
    expect(text).toBe("Tensioning the cables (ramp, 42 %)");
  });
  test("a refusal or abort names the reason", () => {
    const text = calibrationText({ ...base, step: "release", failure: "control refused the calibration torque: the platform is not at the home pose" });
    expect(text).toBe("Stopped: control refused the calibration torque: the platform is not at the home pose");
  });
  test("done: the pre-tensions and the file", () => {
    const done = { ...base, step: "done", tensions: [498.7, 499.3, 485.1, 482.4, 481.2, 499.4, 444.6, 482.7] };
    expect(calibrationText({ ...done, file: "/runs/romp/calibration.textproto" })).toBe(
      "Done: pre-tensions 499 499 485 482 481 499 445 483 N, written to /runs/romp/calibration.textproto",
    );
    expect(calibrationText(done)).toContain("not saved");
  });
});
