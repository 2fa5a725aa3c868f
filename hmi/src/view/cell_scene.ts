// The 3D cell (three.js): frame, pulleys, cables coloured by tension, platform with magnets,
// plates, payload and centre of mass, planned path, setpoint trail and workspace envelope.
// The base frame is z-up. Renders on demand (after new data or a camera move), not continuously.
import {
  AmbientLight,
  AxesHelper,
  Box3,
  Box3Helper,
  BoxGeometry,
  BufferAttribute,
  BufferGeometry,
  Color,
  CylinderGeometry,
  DirectionalLight,
  EdgesGeometry,
  GridHelper,
  Group,
  Line,
  LineBasicMaterial,
  LineDashedMaterial,
  LineSegments,
  Matrix4,
  Mesh,
  MeshStandardMaterial,
  PerspectiveCamera,
  Quaternion,
  Scene,
  SphereGeometry,
  TorusGeometry,
  Vector3,
  WebGLRenderer,
} from "three";
import { OrbitControls } from "three/examples/jsm/controls/OrbitControls.js";
import { LineMaterial } from "three/examples/jsm/lines/LineMaterial.js";
import { LineSegments2 } from "three/examples/jsm/lines/LineSegments2.js";
import { LineSegmentsGeometry } from "three/examples/jsm/lines/LineSegmentsGeometry.js";

import type { CellGeometry, CellSnapshot, Plate } from "../model/messages";
import { categoryColour } from "../model/labels";
import type { PathPoint } from "../model/gcode_path";
import { magnetPlacements, platformSizeFrom } from "../model/platform_layout";
import {
  cableTangentPoint,
  poseMatrix,
  swivelAngleTowards,
  toQuaternion,
  toVector,
} from "../model/pose_math";
import { tensionColour, tensionLevel } from "../model/tension";
import { pixelRatioFor, renderBudget, type RenderBudget } from "./render_budget";

/** Objects on this layer are seen by the 3D view only, not by the onboard camera. */
export const PLATFORM_LAYER = 1;

export const SCENE_BACKGROUND = 0x15181d;
const FRAME_COLOUR = 0x6b7380;
const PULLEY_COLOUR = 0xc9ced6;
const PLATFORM_COLOUR = 0x9aa4b1;
export const MAGNET_ON_COLOUR = 0xffd60a;
export const MAGNET_OFF_COLOUR = 0x4b5563;
const PATH_COLOUR = 0x39c0ff;
const TRAIL_COLOUR = 0xe6e6e6;
const WORKSPACE_COLOUR = 0x5a7fa8;
const COM_COLOUR = 0xff4fd8;
const TRAIL_LENGTH = 1500;

interface PulleyView {
  group: Group; // at the exit point, z along the swivel axis
  wheel: Group; // turns with the swivel angle
  exit: Vector3;
  axis: Vector3;
  radius: number;
  axisQuaternion: Quaternion;
}

export class CellScene {
  readonly scene = new Scene();
  readonly camera: PerspectiveCamera;
  readonly renderer: WebGLRenderer;
  readonly controls: OrbitControls;

  private readonly container: HTMLElement;
  private readonly frame = new Group();
  private readonly pulleys: PulleyView[] = [];
  private readonly pulleyGroup = new Group();
  private readonly cableMaterial: LineMaterial;
  private readonly cables: LineSegments2;
  private readonly platform = new Group();
  private platformBody: Mesh | null = null;
  private readonly magnets = new Group();
  private readonly plates = new Map<number, Mesh>();
  private readonly plateGroup = new Group();
  private readonly centreOfMass: Mesh;
  private readonly setpointMarker = new AxesHelper(0.25);
  private readonly pathLine: Line;
  private readonly trail: Line;
  private readonly trailPositions = new Float32Array(TRAIL_LENGTH * 3);
  private trailCount = 0;
  private workspace: Box3Helper | null = null;
  private readonly payloadLabel: HTMLDivElement;
  private geometry: CellGeometry | null = null;
  private snapshot: CellSnapshot | null = null;
  private anchors: Vector3[] = [];
  private dirty = true;
  private framed = false;
  private frameRequest = 0;
  private readonly budget: RenderBudget; // what the page can afford to draw (render_budget.ts)
  private readonly maxFps: number; // [1/s] from the budget
  private viewSize: [number, number] = [1, 1]; // [px] container size at the last resize
  private lastRender = -Infinity;
  private readonly resizeObserver: ResizeObserver;
  /** Called after each render with the platform pose used (for the onboard camera view). */
  onRendered: (() => void) | null = null;

  constructor(container: HTMLElement) {
    this.container = container;
    const budget = renderBudget();
    this.budget = budget;
    this.maxFps = budget.sceneFps;
    this.renderer = new WebGLRenderer({ antialias: budget.antialias, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(pixelRatioFor(budget, 1, 1, window.devicePixelRatio));
    this.renderer.setClearColor(SCENE_BACKGROUND);
    this.renderer.domElement.dataset.testid = "scene-canvas";
    this.renderer.domElement.dataset.renderMode = budget.software ? "software" : "gpu";
    container.appendChild(this.renderer.domElement);

    this.scene.background = new Color(SCENE_BACKGROUND);
    this.camera = new PerspectiveCamera(45, 1, 0.05, 200);
    this.camera.up.set(0, 0, 1);
    this.camera.layers.enable(PLATFORM_LAYER);
    this.camera.position.set(6, -7, 5);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = false;
    this.controls.addEventListener("change", () => this.requestRender());

    const ambient = new AmbientLight(0xffffff, 0.55);
    const sun = new DirectionalLight(0xffffff, 1.6);
    sun.position.set(3, -4, 8);
    for (const light of [ambient, sun]) {
      light.layers.enableAll();
      this.scene.add(light);
    }

    const grid = new GridHelper(12, 24, 0x3a414c, 0x262b33);
    grid.rotation.x = Math.PI / 2; // into the base xy plane
    this.scene.add(grid, this.frame, this.pulleyGroup, this.plateGroup, this.platform, this.setpointMarker);

    this.cableMaterial = new LineMaterial({ linewidth: 3, vertexColors: true, worldUnits: false });
    this.cables = new LineSegments2(new LineSegmentsGeometry(), this.cableMaterial);
    this.cables.frustumCulled = false;
    this.scene.add(this.cables);

    this.platform.add(this.magnets);
    this.centreOfMass = new Mesh(
      new SphereGeometry(0.05, 16, 12),
      new MeshStandardMaterial({ color: COM_COLOUR, emissive: COM_COLOUR, emissiveIntensity: 0.6 }),
    );
    this.centreOfMass.visible = false;
    this.setOnPlatformLayer(this.centreOfMass);
    this.scene.add(this.centreOfMass);

    this.pathLine = new Line(new BufferGeometry(), new LineDashedMaterial({ color: PATH_COLOUR, dashSize: 0.08, gapSize: 0.05 }));
    this.pathLine.frustumCulled = false;
    const trailGeometry = new BufferGeometry();
    trailGeometry.setAttribute("position", new BufferAttribute(this.trailPositions, 3));
    trailGeometry.setDrawRange(0, 0);
    this.trail = new Line(trailGeometry, new LineBasicMaterial({ color: TRAIL_COLOUR, transparent: true, opacity: 0.7 }));
    this.trail.frustumCulled = false;
    this.scene.add(this.pathLine, this.trail);

    this.payloadLabel = document.createElement("div");
    this.payloadLabel.className = "scene-label";
    this.payloadLabel.dataset.testid = "payload-label";
    this.payloadLabel.hidden = true;
    container.appendChild(this.payloadLabel);

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
  }

  /** Marks the scene changed; it is drawn on the next animation frame (at most maxFps a second). */
  requestRender(): void {
    this.dirty = true;
    // Animation frames only while there is something to draw: an idle page costs nothing.
    if (this.frameRequest === 0) this.frameRequest = requestAnimationFrame(this.loop);
  }

  setGeometry(geometry: CellGeometry): void {
    this.geometry = geometry;
    this.anchors = geometry.cables.map((c) => toVector(c.anchor));
    this.buildFrame(geometry);
    this.buildPulleys(geometry);
    this.buildPlatform(geometry);
    this.buildWorkspace(geometry);
    if (!this.framed) {
      this.frameCell();
    }
    this.updateDynamic();
  }

  setSnapshot(snapshot: CellSnapshot): void {
    this.snapshot = snapshot;
    const setpoint = snapshot.pose_setpoint?.position;
    if (setpoint) {
      this.pushTrail(setpoint.x, setpoint.y, setpoint.z);
    }
    this.updateDynamic();
  }

  setProgramPath(points: PathPoint[]): void {
    const positions = new Float32Array(points.length * 3);
    points.forEach((p, i) => positions.set([p.x, p.y, p.z], i * 3));
    const geometry = new BufferGeometry();
    geometry.setAttribute("position", new BufferAttribute(positions, 3));
    this.pathLine.geometry.dispose();
    this.pathLine.geometry = geometry;
    this.pathLine.computeLineDistances();
    this.pathLine.visible = points.length >= 2;
    this.requestRender();
  }

  clearTrail(): void {
    this.trailCount = 0;
    this.trail.geometry.setDrawRange(0, 0);
    this.requestRender();
  }

  /** Platform pose in the base frame as drawn (estimate, else setpoint, else home). */
  platformMatrix(): Matrix4 {
    const s = this.snapshot;
    const pose = s?.pose_estimate?.position ? s.pose_estimate : s?.pose_setpoint?.position ? s.pose_setpoint : this.geometry?.home_pose;
    return poseMatrix(pose ?? null);
  }

  /** Looks at the whole cell. */
  frameCell(): void {
    const box = new Box3();
    for (const p of this.pulleys) box.expandByPoint(p.exit);
    const ws = this.geometry?.workspace;
    if (ws?.min && ws.max) {
      box.expandByPoint(toVector(ws.min)).expandByPoint(toVector(ws.max));
    }
    if (box.isEmpty()) {
      box.set(new Vector3(-2, -2, 0), new Vector3(2, 2, 3));
    }
    box.expandByPoint(new Vector3(box.min.x, box.min.y, 0));
    const centre = box.getCenter(new Vector3());
    const size = box.getSize(new Vector3()).length();
    this.controls.target.copy(centre);
    this.camera.position.copy(centre).add(new Vector3(0.75, -1.0, 0.6).normalize().multiplyScalar(size * 1.25));
    this.camera.near = Math.max(0.01, size / 500);
    this.camera.far = size * 20;
    this.camera.updateProjectionMatrix();
    this.controls.update();
    this.framed = this.pulleys.length > 0;
    this.requestRender();
  }

  dispose(): void {
    cancelAnimationFrame(this.frameRequest);
    this.frameRequest = 0;
    this.resizeObserver.disconnect();
    this.controls.dispose();
    this.renderer.dispose();
  }

  // -------------------------------------------------------------------------------------------

  private loop = (now: number = performance.now()): void => {
    this.frameRequest = 0;
    if (!this.dirty) {
      return;
    }
    // At most maxFps: snapshots come at up to 100 Hz and the panel PC may render in software.
    if (now - this.lastRender < 1000 / this.maxFps - 2) {
      this.frameRequest = requestAnimationFrame(this.loop);
      return;
    }
    this.lastRender = now;
    this.dirty = false;
    this.renderer.render(this.scene, this.camera);
    this.placePayloadLabel();
    this.onRendered?.();
  };

  private resize(): void {
    const width = Math.max(1, this.container.clientWidth);
    const height = Math.max(1, this.container.clientHeight);
    this.viewSize = [width, height];
    this.renderer.setPixelRatio(pixelRatioFor(this.budget, width, height, window.devicePixelRatio));
    this.renderer.setSize(width, height, false);
    this.renderer.domElement.style.width = "100%";
    this.renderer.domElement.style.height = "100%";
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.cableMaterial.resolution.set(width, height);
    this.requestRender();
  }

  private setOnPlatformLayer(object: { layers: { set: (layer: number) => void } }): void {
    object.layers.set(PLATFORM_LAYER);
  }

  private buildFrame(geometry: CellGeometry): void {
    disposeChildren(this.frame);
    const exits = geometry.cables.map((c) => toVector(c.exit_point));
    const posts = clusterPosts(exits, 0.3);
    const material = new MeshStandardMaterial({ color: FRAME_COLOUR, metalness: 0.3, roughness: 0.7 });
    const topZ = Math.max(0, ...posts.map((p) => p.z));
    const thickness = Math.max(0.04, Math.min(0.12, topZ * 0.025));
    for (const post of posts) {
      if (post.z <= 0.01) continue;
      const mesh = new Mesh(new BoxGeometry(thickness, thickness, post.z), material);
      mesh.position.set(post.x, post.y, post.z / 2);
      this.frame.add(mesh);
    }
    // Beams between the tops of the tall posts, around their centroid.
    const tall = posts.filter((p) => p.z >= topZ * 0.8);
    if (tall.length >= 3) {
      const centre = tall.reduce((c, p) => c.add(p), new Vector3()).divideScalar(tall.length);
      tall.sort((a, b) => Math.atan2(a.y - centre.y, a.x - centre.x) - Math.atan2(b.y - centre.y, b.x - centre.x));
      for (let i = 0; i < tall.length; ++i) {
        const a = new Vector3(tall[i].x, tall[i].y, topZ);
        const b = new Vector3(tall[(i + 1) % tall.length].x, tall[(i + 1) % tall.length].y, topZ);
        const length = a.distanceTo(b);
        if (length < 1e-3) continue;
        const beam = new Mesh(new BoxGeometry(length, thickness * 0.8, thickness * 0.8), material);
        beam.position.copy(a).add(b).multiplyScalar(0.5);
        beam.rotation.z = Math.atan2(b.y - a.y, b.x - a.x);
        this.frame.add(beam);
      }
    }
    this.requestRender();
  }

  private buildPulleys(geometry: CellGeometry): void {
    disposeChildren(this.pulleyGroup);
    this.pulleys.length = 0;
    const material = new MeshStandardMaterial({ color: PULLEY_COLOUR, metalness: 0.6, roughness: 0.35 });
    const axleMaterial = new MeshStandardMaterial({ color: 0x3d434c });
    for (const cable of geometry.cables) {
      const exit = toVector(cable.exit_point);
      const axisVector = toVector(cable.pulley_axis, new Vector3(0, 0, 1));
      const axis = axisVector.lengthSq() > 0 ? axisVector.normalize() : new Vector3(0, 0, 1);
      const radius = cable.pulley_radius > 0 ? cable.pulley_radius : 0;
      const shown = radius > 0 ? radius : 0.03;
      const group = new Group();
      group.position.copy(exit);
      const axisQuaternion = new Quaternion().setFromUnitVectors(new Vector3(0, 0, 1), axis);
      group.quaternion.copy(axisQuaternion);
      const wheel = new Group();
      // Torus in the plane spanned by local x (swivel direction) and local z (the axis).
      const torus = new Mesh(new TorusGeometry(shown, shown * 0.18, 8, 32), material);
      torus.rotation.x = Math.PI / 2;
      torus.position.x = radius;
      const hub = new Mesh(new CylinderGeometry(shown * 0.25, shown * 0.25, shown * 0.5, 12), axleMaterial);
      hub.position.x = radius;
      wheel.add(torus, hub);
      // Swivel bearing: a short vertical cylinder on the axis.
      const bearing = new Mesh(new CylinderGeometry(shown * 0.3, shown * 0.3, shown * 0.8, 12), axleMaterial);
      bearing.rotation.x = Math.PI / 2;
      bearing.position.z = -shown * 0.6;
      group.add(wheel, bearing);
      this.pulleyGroup.add(group);
      this.pulleys.push({ group, wheel, exit, axis, radius, axisQuaternion });
    }
    this.requestRender();
  }

  private buildPlatform(geometry: CellGeometry): void {
    if (this.platformBody) {
      this.platform.remove(this.platformBody);
      disposeObject(this.platformBody);
    }
    disposeChildren(this.magnets);
    const size = platformSizeFrom(geometry.platform_size, geometry.cables.map((c) => c.anchor));
    const body = new Mesh(
      new BoxGeometry(size.x, size.y, size.z),
      new MeshStandardMaterial({ color: PLATFORM_COLOUR, metalness: 0.4, roughness: 0.5, transparent: true, opacity: 0.55 }),
    );
    const edges = new LineSegments(new EdgesGeometry(body.geometry), new LineBasicMaterial({ color: 0xe8edf3 }));
    body.add(edges);
    body.layers.set(PLATFORM_LAYER);
    edges.layers.set(PLATFORM_LAYER);
    this.platformBody = body;
    this.platform.add(body);
    const axes = new AxesHelper(Math.max(size.x, size.y) * 0.6);
    axes.layers.set(PLATFORM_LAYER);
    body.add(axes);
    for (const placement of magnetPlacements(geometry, size)) {
      const magnet = new Mesh(
        new CylinderGeometry(placement.radius, placement.radius, 0.04, 24),
        new MeshStandardMaterial({ color: MAGNET_OFF_COLOUR, emissive: 0x000000 }),
      );
      magnet.rotation.x = Math.PI / 2;
      magnet.position.set(placement.centre.x, placement.centre.y, placement.centre.z - 0.02);
      magnet.layers.set(PLATFORM_LAYER);
      this.magnets.add(magnet);
    }
    this.requestRender();
  }

  private buildWorkspace(geometry: CellGeometry): void {
    if (this.workspace) {
      this.scene.remove(this.workspace);
      disposeObject(this.workspace);
      this.workspace = null;
    }
    const ws = geometry.workspace;
    if (ws?.min && ws.max) {
      this.workspace = new Box3Helper(new Box3(toVector(ws.min), toVector(ws.max)), WORKSPACE_COLOUR);
      this.scene.add(this.workspace);
    }
    this.requestRender();
  }

  private pushTrail(x: number, y: number, z: number): void {
    if (this.trailCount > 0) {
      const i = (this.trailCount - 1) * 3;
      const p = this.trailPositions;
      if (Math.abs(p[i] - x) + Math.abs(p[i + 1] - y) + Math.abs(p[i + 2] - z) < 0.002) {
        return; // not moved
      }
    }
    if (this.trailCount === TRAIL_LENGTH) {
      this.trailPositions.copyWithin(0, 3);
      this.trailCount -= 1;
    }
    this.trailPositions.set([x, y, z], this.trailCount * 3);
    this.trailCount += 1;
    const attribute = this.trail.geometry.getAttribute("position") as BufferAttribute;
    attribute.needsUpdate = true;
    this.trail.geometry.setDrawRange(0, this.trailCount);
  }

  private updateDynamic(): void {
    const snapshot = this.snapshot;
    const geometry = this.geometry;
    const platform = this.platformMatrix();
    this.platform.matrixAutoUpdate = false;
    this.platform.matrix.copy(platform);
    this.platform.matrixWorldNeedsUpdate = true;

    const setpoint = snapshot?.pose_setpoint;
    this.setpointMarker.visible = Boolean(setpoint?.position);
    if (setpoint?.position) {
      this.setpointMarker.position.copy(toVector(setpoint.position));
      this.setpointMarker.quaternion.copy(toQuaternion(setpoint.orientation));
    }

    // Cables and pulleys.
    const positions: number[] = [];
    const colours: number[] = [];
    const colour = new Color();
    const levels: string[] = [];
    this.pulleys.forEach((pulley, i) => {
      const anchor = (this.anchors[i] ?? new Vector3()).clone().applyMatrix4(platform);
      const state = snapshot?.cables[i];
      const swivel =
        state && Number.isFinite(state.swivel_angle) && snapshot?.cables.length === this.pulleys.length
          ? state.swivel_angle
          : swivelAngleTowards(pulley.exit, pulley.axis, anchor);
      pulley.wheel.rotation.z = swivel;
      // The gateway's IGM II tangent point when it sends one (same model as control), else our own.
      const tangent =
        state?.tangent_point && snapshot?.cables.length === this.pulleys.length
          ? toVector(state.tangent_point)
          : cableTangentPoint(pulley.exit, pulley.axis, swivel, pulley.radius, anchor);
      positions.push(tangent.x, tangent.y, tangent.z, anchor.x, anchor.y, anchor.z);
      const cable = geometry?.cables[i];
      const min = state && state.tension_max > state.tension_min ? state.tension_min : (cable?.tension_min ?? NaN);
      const max = state && state.tension_max > state.tension_min ? state.tension_max : (cable?.tension_max ?? NaN);
      colour.setHex(tensionColour(state ? state.tension : NaN, min, max));
      levels.push(tensionLevel(state ? state.tension : NaN, min, max));
      colours.push(colour.r, colour.g, colour.b, colour.r, colour.g, colour.b);
    });
    // Test hook (tests/e2e): the tension level of each cable as drawn ("ok near limit unknown ...").
    const levelText = levels.join(" ");
    if (this.renderer.domElement.dataset.cableLevels !== levelText) this.renderer.domElement.dataset.cableLevels = levelText;
    if (positions.length > 0) {
      const lines = new LineSegmentsGeometry();
      lines.setPositions(positions);
      lines.setColors(colours);
      this.cables.geometry.dispose();
      this.cables.geometry = lines;
      this.cables.visible = true;
    } else {
      this.cables.visible = false;
    }

    // Magnets.
    const magnetStates = snapshot?.magnets ?? [];
    this.magnets.children.forEach((child, i) => {
      const state = magnetStates.find((m) => m.index === i);
      const material = (child as Mesh).material as MeshStandardMaterial;
      const on = state?.on ?? false;
      material.color.setHex(on ? MAGNET_ON_COLOUR : MAGNET_OFF_COLOUR);
      material.emissive.setHex(on ? 0x664d00 : 0x000000);
    });

    this.updatePlates(snapshot?.plates ?? []);

    // Centre of mass of the payload (platform frame).
    const payload = snapshot?.payload;
    if (payload?.centre_of_mass && payload.valid) {
      this.centreOfMass.position.copy(toVector(payload.centre_of_mass).applyMatrix4(platform));
      this.centreOfMass.visible = true;
    } else {
      this.centreOfMass.visible = false;
    }
    this.requestRender();
  }

  private updatePlates(plates: Plate[]): void {
    const seen = new Set<number>();
    for (const plate of plates) {
      seen.add(plate.id);
      let mesh = this.plates.get(plate.id);
      if (!mesh) {
        mesh = new Mesh(new BoxGeometry(1, 1, 1), new MeshStandardMaterial({ roughness: 0.6, metalness: 0.5 }));
        const edges = new LineSegments(new EdgesGeometry(mesh.geometry), new LineBasicMaterial({ color: 0xffffff }));
        mesh.add(edges);
        this.plates.set(plate.id, mesh);
        this.plateGroup.add(mesh);
      }
      const size = plate.size ?? { x: 0.5, y: 0.5, z: 0.01 };
      mesh.scale.set(Math.max(size.x, 1e-3), Math.max(size.y, 1e-3), Math.max(size.z, 1e-3));
      mesh.position.copy(toVector(plate.pose?.position));
      mesh.quaternion.copy(toQuaternion(plate.pose?.orientation));
      const material = mesh.material as MeshStandardMaterial;
      material.color.setHex(categoryColour(plate.category));
      material.emissive.setHex(plate.attached ? 0x202020 : 0x000000);
    }
    for (const [id, mesh] of this.plates) {
      if (!seen.has(id)) {
        this.plateGroup.remove(mesh);
        disposeObject(mesh);
        this.plates.delete(id);
      }
    }
  }

  private placePayloadLabel(): void {
    const payload = this.snapshot?.payload;
    if (!payload) {
      this.payloadLabel.hidden = true;
      return;
    }
    const at = this.centreOfMass.visible
      ? this.centreOfMass.position.clone()
      : new Vector3().setFromMatrixPosition(this.platformMatrix());
    const ndc = at.project(this.camera);
    if (ndc.z > 1 || Math.abs(ndc.x) > 1.2 || Math.abs(ndc.y) > 1.2) {
      this.payloadLabel.hidden = true;
      return;
    }
    this.payloadLabel.hidden = false;
    const text = payload.valid ? `Payload ${payload.mass.toFixed(1)} kg` : "Payload: estimating";
    if (this.payloadLabel.textContent !== text) this.payloadLabel.textContent = text;
    // The container size of the last resize: reading clientWidth here would force a layout per frame.
    const [width, height] = this.viewSize;
    this.payloadLabel.style.transform = `translate(${((ndc.x + 1) / 2) * width + 12}px, ${((1 - ndc.y) / 2) * height - 12}px)`;
  }
}

/** Posts of the frame: exit points closer than `radius` in plan share one post up to the highest. */
export function clusterPosts(points: Vector3[], radius: number): Vector3[] {
  const posts: { x: number; y: number; z: number; n: number }[] = [];
  for (const p of points) {
    const post = posts.find((q) => Math.hypot(q.x / q.n - p.x, q.y / q.n - p.y) < radius);
    if (post) {
      post.x += p.x;
      post.y += p.y;
      post.n += 1;
      post.z = Math.max(post.z, p.z);
    } else {
      posts.push({ x: p.x, y: p.y, z: p.z, n: 1 });
    }
  }
  return posts.map((p) => new Vector3(p.x / p.n, p.y / p.n, p.z));
}

function disposeObject(object: { traverse: (f: (o: unknown) => void) => void }): void {
  object.traverse((o) => {
    const mesh = o as { geometry?: { dispose(): void }; material?: { dispose(): void } | { dispose(): void }[] };
    mesh.geometry?.dispose();
    if (Array.isArray(mesh.material)) mesh.material.forEach((m) => m.dispose());
    else mesh.material?.dispose();
  });
}

function disposeChildren(group: Group): void {
  for (const child of [...group.children]) {
    group.remove(child);
    disposeObject(child);
  }
}
