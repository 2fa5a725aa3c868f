// Onboard-camera view: a virtual camera fixed under the platform (CameraInfo.mount in the platform
// frame, composed with the platform pose), showing the live stream when the cell has one and the
// rendered digital twin otherwise, with AR overlays projected from the same camera: magnet
// footprints and states, plate outlines and categories, and the target marker.
//
// Camera frame convention (three.js / OpenGL): the camera looks along -z of its frame, x to the
// right of the image, y up. An identity mount therefore looks straight down from the platform.
import { Matrix4, PerspectiveCamera, Quaternion, Vector3, WebGLRenderer } from "three";

import type { CameraInfo, CellGeometry, CellSnapshot } from "../model/messages";
import { categoryColour } from "../model/labels";
import { magnetPlacements, platformSizeFrom } from "../model/platform_layout";
import { poseMatrix, toVector } from "../model/pose_math";
import { colourCss } from "../model/tension";
import { MAGNET_OFF_COLOUR, MAGNET_ON_COLOUR, SCENE_BACKGROUND, type CellScene } from "./cell_scene";
import { renderBudget } from "./render_budget";

const SVG_NS = "http://www.w3.org/2000/svg";
const DEFAULT_CAMERA: CameraInfo = {
  stream_url: "",
  mount: null,
  horizontal_fov: (70 * Math.PI) / 180,
  width: 1280,
  height: 720,
};

export type CameraSource = "live" | "rendered" | "none";

export class OnboardCameraView {
  private readonly container: HTMLElement;
  private readonly cell: CellScene;
  private readonly renderer: WebGLRenderer;
  private readonly camera = new PerspectiveCamera(60, 16 / 9, 0.02, 100);
  private readonly overlay: SVGSVGElement;
  private readonly sourceNote: HTMLElement;
  private stream: HTMLImageElement | HTMLVideoElement | null = null;
  private info: CameraInfo = DEFAULT_CAMERA;
  private geometry: CellGeometry | null = null;
  private snapshot: CellSnapshot | null = null;
  private source: CameraSource = "none";
  private streamFailed = false;
  private pending = true;

  constructor(container: HTMLElement, cell: CellScene) {
    this.container = container;
    this.cell = cell;
    this.camera.up.set(0, 1, 0);
    this.renderer = new WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(1);
    this.renderer.setClearColor(SCENE_BACKGROUND);
    this.renderer.domElement.className = "camera-canvas";
    this.renderer.domElement.dataset.testid = "camera-canvas";
    container.appendChild(this.renderer.domElement);
    this.overlay = document.createElementNS(SVG_NS, "svg");
    this.overlay.classList.add("camera-overlay");
    this.overlay.dataset.testid = "camera-overlay";
    container.appendChild(this.overlay);
    this.sourceNote = document.createElement("div");
    this.sourceNote.className = "camera-note";
    this.sourceNote.dataset.testid = "camera-source";
    container.appendChild(this.sourceNote);
    this.applyInfo();
    new ResizeObserver(() => this.update()).observe(container);
    setInterval(() => this.flush(), 1000 / renderBudget().cameraFps);
  }

  setGeometry(geometry: CellGeometry): void {
    this.geometry = geometry;
    const info = geometry.camera ?? DEFAULT_CAMERA;
    const streamChanged = info.stream_url !== this.info.stream_url;
    this.info = {
      stream_url: info.stream_url,
      mount: info.mount,
      horizontal_fov: info.horizontal_fov > 0 ? info.horizontal_fov : DEFAULT_CAMERA.horizontal_fov,
      width: info.width > 0 ? info.width : DEFAULT_CAMERA.width,
      height: info.height > 0 ? info.height : DEFAULT_CAMERA.height,
    };
    if (streamChanged) {
      this.streamFailed = false;
    }
    this.applyInfo();
    this.update();
  }

  setSnapshot(snapshot: CellSnapshot): void {
    this.snapshot = snapshot;
  }

  /** Asks for a redraw; drawn at most renderBudget().cameraFps times a second. Called after each 3D render. */
  update(): void {
    this.pending = true;
  }

  private flush(): void {
    if (!this.pending) return;
    this.pending = false;
    this.draw();
  }

  private draw(): void {
    const platform = this.cell.platformMatrix();
    const cameraPose = platform.clone().multiply(poseMatrix(this.info.mount));
    cameraPose.decompose(this.camera.position, this.camera.quaternion, new Vector3());
    this.camera.updateMatrixWorld(true);
    if (this.source !== "live") {
      this.renderer.render(this.cell.scene, this.camera);
    }
    this.drawOverlay(platform);
  }

  private applyInfo(): void {
    const { width, height } = this.info;
    const aspect = width / height;
    this.container.style.aspectRatio = `${width} / ${height}`;
    this.camera.aspect = aspect;
    this.camera.fov = (2 * Math.atan(Math.tan(this.info.horizontal_fov / 2) / aspect) * 180) / Math.PI;
    this.camera.updateProjectionMatrix();
    const renderWidth = Math.min(960, width);
    this.renderer.setSize(renderWidth, Math.round(renderWidth / aspect), false);
    this.overlay.setAttribute("viewBox", `0 0 ${width} ${height}`);
    this.overlay.setAttribute("preserveAspectRatio", "none");

    const url = this.info.stream_url;
    if (url && !this.streamFailed) {
      if (!this.stream || this.stream.dataset.url !== url) {
        this.stream?.remove();
        const isVideo = /\.(mp4|webm|ogv|ogg|m3u8)(\?|#|$)/i.test(url);
        const element = isVideo ? document.createElement("video") : document.createElement("img");
        element.className = "camera-stream";
        element.dataset.testid = "camera-stream";
        element.dataset.url = url;
        element.addEventListener("error", () => {
          this.streamFailed = true;
          this.stream?.remove();
          this.stream = null;
          this.setSource("rendered", "Camera stream not available: showing the digital twin");
          this.update();
        });
        const onLive = () => this.setSource("live", "Live camera");
        if (element instanceof HTMLVideoElement) {
          element.muted = true;
          element.autoplay = true;
          element.playsInline = true;
          element.addEventListener("playing", onLive);
        } else {
          element.alt = "Onboard camera";
          element.addEventListener("load", onLive);
        }
        element.src = url;
        this.container.insertBefore(element, this.overlay);
        this.stream = element;
      }
      if (this.source !== "live") {
        this.setSource("rendered", "Connecting to the camera stream: showing the digital twin");
      }
    } else {
      this.stream?.remove();
      this.stream = null;
      this.setSource(
        "rendered",
        this.streamFailed ? "Camera stream not available: showing the digital twin" : "No camera stream: showing the digital twin",
      );
    }
  }

  private setSource(source: CameraSource, text: string): void {
    this.source = source;
    this.sourceNote.textContent = text;
    this.container.dataset.source = source;
  }

  private project(point: Vector3): { x: number; y: number } | null {
    const inCamera = point.clone().applyMatrix4(this.camera.matrixWorldInverse);
    if (inCamera.z > -this.camera.near) {
      return null; // behind the camera
    }
    const ndc = point.clone().project(this.camera);
    return { x: ((ndc.x + 1) / 2) * this.info.width, y: ((1 - ndc.y) / 2) * this.info.height };
  }

  /** Height [m] of the surface under a base-frame point: the top of a plate below it, else the floor. */
  private surfaceBelow(point: Vector3): number {
    let surface = 0;
    for (const plate of this.snapshot?.plates ?? []) {
      if (!plate.pose?.position || !plate.size) continue;
      const inPlate = point.clone().applyMatrix4(poseMatrix(plate.pose).invert());
      const top = plate.pose.position.z + plate.size.z / 2;
      if (Math.abs(inPlate.x) <= plate.size.x / 2 && Math.abs(inPlate.y) <= plate.size.y / 2 && top <= point.z + 1e-6) {
        surface = Math.max(surface, top);
      }
    }
    return surface;
  }

  private drawOverlay(platform: Matrix4): void {
    const svg = this.overlay;
    svg.replaceChildren();
    const geometry = this.geometry;
    const snapshot = this.snapshot;
    if (!geometry) {
      return;
    }
    const scale = this.info.width / 1280; // stroke and text sizes relative to a 1280 px image
    const size = platformSizeFrom(geometry.platform_size, geometry.cables.map((c) => c.anchor));

    // Plates: outline of the top face, category and mass.
    for (const plate of snapshot?.plates ?? []) {
      if (!plate.pose || !plate.size) continue;
      const m = poseMatrix(plate.pose);
      const { x: sx, y: sy, z: sz } = plate.size;
      const corners = [
        [-1, -1],
        [1, -1],
        [1, 1],
        [-1, 1],
      ].map(([a, b]) => this.project(new Vector3((a * sx) / 2, (b * sy) / 2, sz / 2).applyMatrix4(m)));
      if (corners.some((c) => c === null)) continue;
      const points = corners as { x: number; y: number }[];
      const colour = colourCss(categoryColour(plate.category));
      svg.append(
        element("polygon", {
          points: points.map((p) => `${p.x},${p.y}`).join(" "),
          fill: colour,
          "fill-opacity": "0.18",
          stroke: colour,
          "stroke-width": String(4 * scale),
          "data-testid": `ar-plate-${plate.id}`,
        }),
      );
      const label = `Plate ${plate.id} · ${plate.category || "no category"} · ${plate.mass.toFixed(1)} kg${plate.attached ? " · held" : ""}`;
      svg.append(text(label, Math.min(...points.map((p) => p.x)), Math.min(...points.map((p) => p.y)) - 8 * scale, colour, 22 * scale));
    }

    // Magnet footprints: each magnet's circle dropped onto the surface below it.
    const states = snapshot?.magnets ?? [];
    magnetPlacements(geometry, size).forEach((placement, i) => {
      const centre = toVector(placement.centre).applyMatrix4(platform);
      const surface = this.surfaceBelow(centre);
      const ring: { x: number; y: number }[] = [];
      const rotation = new Quaternion().setFromRotationMatrix(platform);
      for (let k = 0; k < 24; ++k) {
        const angle = (2 * Math.PI * k) / 24;
        const p = new Vector3(placement.radius * Math.cos(angle), placement.radius * Math.sin(angle), 0)
          .applyQuaternion(rotation)
          .add(centre);
        p.z = surface;
        const projected = this.project(p);
        if (!projected) return;
        ring.push(projected);
      }
      const state = states.find((s) => s.index === i);
      const on = state?.on ?? false;
      const colour = colourCss(on ? MAGNET_ON_COLOUR : MAGNET_OFF_COLOUR);
      svg.append(
        element("polygon", {
          points: ring.map((p) => `${p.x},${p.y}`).join(" "),
          fill: colour,
          "fill-opacity": on ? "0.35" : "0.1",
          stroke: on ? colour : "#c0c6cf",
          "stroke-width": String(3 * scale),
          "stroke-dasharray": on ? "" : `${8 * scale} ${6 * scale}`,
          "data-testid": `ar-magnet-${i}`,
        }),
      );
      const cx = ring.reduce((s, p) => s + p.x, 0) / ring.length;
      const cy = ring.reduce((s, p) => s + p.y, 0) / ring.length;
      const status = on ? (state?.plate_attached ? "ON, holding" : "ON") : "off";
      svg.append(text(`M${i + 1} ${status}`, cx, cy + 6 * scale, on ? colour : "#e6e9ee", 20 * scale, "middle"));
    });

    // Target marker: the commanded position dropped onto the surface below it.
    const target = snapshot?.pose_setpoint?.position;
    if (target) {
      const point = new Vector3(target.x, target.y, target.z);
      const surface = this.surfaceBelow(point);
      const drop = point.z - surface;
      point.z = surface;
      const p = this.project(point);
      if (p) {
        const r = 26 * scale;
        const colour = "#39c0ff";
        svg.append(
          element("circle", { cx: String(p.x), cy: String(p.y), r: String(r), fill: "none", stroke: colour, "stroke-width": String(3 * scale), "data-testid": "ar-target" }),
          element("line", { x1: String(p.x - 1.8 * r), y1: String(p.y), x2: String(p.x + 1.8 * r), y2: String(p.y), stroke: colour, "stroke-width": String(2 * scale) }),
          element("line", { x1: String(p.x), y1: String(p.y - 1.8 * r), x2: String(p.x), y2: String(p.y + 1.8 * r), stroke: colour, "stroke-width": String(2 * scale) }),
          text(`Target · ${drop.toFixed(2)} m below`, p.x + 2 * r, p.y - r, colour, 20 * scale),
        );
      }
    }
  }
}

function element(name: string, attributes: Record<string, string>): SVGElement {
  const node = document.createElementNS(SVG_NS, name);
  for (const [key, value] of Object.entries(attributes)) {
    if (value !== "") node.setAttribute(key, value);
  }
  return node;
}

function text(content: string, x: number, y: number, fill: string, size: number, anchor = "start"): SVGElement {
  const node = element("text", {
    x: String(x),
    y: String(y),
    fill,
    "font-size": String(size),
    "text-anchor": anchor,
    "paint-order": "stroke",
    stroke: "#000",
    "stroke-width": String(size / 6),
  });
  node.textContent = content;
  return node;
}
