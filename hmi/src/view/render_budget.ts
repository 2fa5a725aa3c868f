// How much drawing the page can afford. Without a GPU (a panel PC rendering WebGL in software,
// SwiftShader / llvmpipe) every WebGL frame is rasterized on the CPU and read back synchronously on
// the page's one main thread when it is composited, so a 30 fps twin and a 15 fps onboard view
// leave the main thread no time for the teleop stream, the dead-man and the e-stop. In software
// mode the HMI draws less: no multisampling, the 3D scene at 10 fps and at most 0.6 megapixels
// (scaled up by the browser), the onboard camera at 5 fps.

export interface RenderBudget {
  software: boolean; // WebGL runs without a GPU
  renderer: string; // WebGL renderer string ("" when unknown)
  antialias: boolean; // multisampled drawing buffers
  sceneFps: number; // [1/s] 3D scene at most
  cameraFps: number; // [1/s] onboard camera view at most
  scenePixels: number; // [px] drawing buffer of the 3D scene at most (width x height)
}

export const GPU_BUDGET: Readonly<RenderBudget> = {
  software: false,
  renderer: "",
  antialias: true,
  sceneFps: 30,
  cameraFps: 15,
  scenePixels: Number.POSITIVE_INFINITY,
};
export const SOFTWARE_BUDGET: Readonly<RenderBudget> = {
  software: true,
  renderer: "",
  antialias: false,
  sceneFps: 10,
  cameraFps: 5,
  scenePixels: 600_000,
};

/** Device pixels per CSS pixel for a view of width x height CSS pixels within the budget. */
export function pixelRatioFor(budget: RenderBudget, width: number, height: number, devicePixelRatio: number): number {
  const wanted = Math.min(devicePixelRatio > 0 ? devicePixelRatio : 1, budget.software ? 1 : 2);
  const area = Math.max(1, width) * Math.max(1, height);
  return Math.min(wanted, Math.sqrt(budget.scenePixels / area));
}

/** True for the WebGL renderer strings of CPU rasterizers. */
export function isSoftwareRenderer(renderer: string): boolean {
  return /swiftshader|llvmpipe|softpipe|software|basic render/i.test(renderer);
}

/** The budget for a WebGL renderer string. */
export function budgetFor(renderer: string): RenderBudget {
  return { ...(isSoftwareRenderer(renderer) ? SOFTWARE_BUDGET : GPU_BUDGET), renderer };
}

let cached: RenderBudget | null = null;

/** The budget of this page: probes WebGL once (a throw-away context) and caches the answer. */
export function renderBudget(): RenderBudget {
  if (cached) return cached;
  let renderer = "";
  try {
    const canvas = document.createElement("canvas");
    const gl = (canvas.getContext("webgl2") ?? canvas.getContext("webgl")) as WebGLRenderingContext | null;
    if (gl) {
      const info = gl.getExtension("WEBGL_debug_renderer_info");
      renderer = String(gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER) ?? "");
      gl.getExtension("WEBGL_lose_context")?.loseContext();
    }
  } catch {
    renderer = "";
  }
  cached = budgetFor(renderer);
  return cached;
}
