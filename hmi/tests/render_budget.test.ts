import { describe, expect, test } from "vitest";

import { budgetFor, GPU_BUDGET, isSoftwareRenderer, pixelRatioFor, SOFTWARE_BUDGET } from "../src/view/render_budget";

describe("render budget", () => {
  test("CPU rasterizers are software renderers", () => {
    // The string of Debian Chromium with --disable-gpu (the HMI e2e browser).
    expect(isSoftwareRenderer("ANGLE (Google, Vulkan 1.3.0 (SwiftShader Device (Subzero) (0x0000C0DE)), SwiftShader driver)")).toBe(true);
    expect(isSoftwareRenderer("llvmpipe (LLVM 15.0.6, 256 bits)")).toBe(true);
    expect(isSoftwareRenderer("Microsoft Basic Render Driver")).toBe(true);
    expect(isSoftwareRenderer("ANGLE (Intel, Mesa Intel(R) UHD Graphics 620 (KBL GT2), OpenGL 4.6)")).toBe(false);
    expect(isSoftwareRenderer("")).toBe(false);
  });

  test("software rendering draws less: no multisampling, fewer frames", () => {
    const software = budgetFor("SwiftShader driver");
    expect(software.software).toBe(true);
    expect(software.antialias).toBe(false);
    expect(software.sceneFps).toBeLessThan(GPU_BUDGET.sceneFps);
    expect(software.cameraFps).toBeLessThan(GPU_BUDGET.cameraFps);
    expect(software.renderer).toBe("SwiftShader driver");
    const gpu = budgetFor("NVIDIA GeForce RTX 3060");
    expect(gpu).toEqual({ ...GPU_BUDGET, renderer: "NVIDIA GeForce RTX 3060" });
    expect(SOFTWARE_BUDGET.sceneFps).toBeGreaterThan(0);
  });

  test("the software scene stays within its pixel budget, the GPU one keeps the device resolution", () => {
    const software = budgetFor("SwiftShader driver");
    const ratio = pixelRatioFor(software, 1300, 800, 1);
    expect(ratio).toBeLessThan(1);
    expect(1300 * ratio * 800 * ratio).toBeCloseTo(SOFTWARE_BUDGET.scenePixels, -2);
    expect(pixelRatioFor(software, 400, 300, 2)).toBe(1); // small views: at most 1 device px per CSS px
    const gpu = budgetFor("NVIDIA GeForce RTX 3060");
    expect(pixelRatioFor(gpu, 1300, 800, 2)).toBe(2);
    expect(pixelRatioFor(gpu, 1300, 800, 3)).toBe(2);
    expect(pixelRatioFor(gpu, 1300, 800, 0)).toBe(1);
  });
});
