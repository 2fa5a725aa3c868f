// On-screen joystick: drag the knob with a finger, a pen or the mouse (pointer events with
// capture, so a drag keeps working outside the pad). Springs back to the centre when released.
// value: x to the right, y up, both in [-1, 1] (clipped to the unit disc, or a square for sliders).

export interface JoystickOptions {
  testId: string;
  label: string;
  xLabel: string;
  yLabel: string;
}

export class Joystick {
  readonly element: HTMLDivElement;
  private readonly knob: HTMLDivElement;
  private pointerId: number | null = null;
  private disabled = false;
  x = 0;
  y = 0;
  onChange: (() => void) | null = null;

  constructor(options: JoystickOptions) {
    const pad = document.createElement("div");
    pad.className = "joystick";
    pad.dataset.testid = options.testId;
    pad.setAttribute("role", "slider");
    pad.setAttribute("aria-label", options.label);
    pad.innerHTML = `<span class="joystick-axis joystick-axis-y">${options.yLabel}</span><span class="joystick-axis joystick-axis-x">${options.xLabel}</span>`;
    this.knob = document.createElement("div");
    this.knob.className = "joystick-knob";
    pad.appendChild(this.knob);
    this.element = pad;
    pad.addEventListener("pointerdown", (event) => this.onDown(event));
    pad.addEventListener("pointermove", (event) => this.onMove(event));
    pad.addEventListener("pointerup", (event) => this.onUp(event));
    pad.addEventListener("pointercancel", (event) => this.onUp(event));
    pad.addEventListener("lostpointercapture", (event) => this.onUp(event));
    pad.addEventListener("contextmenu", (event) => event.preventDefault());
  }

  setDisabled(disabled: boolean): void {
    this.disabled = disabled;
    this.element.classList.toggle("disabled", disabled);
    this.element.setAttribute("aria-disabled", String(disabled));
    if (disabled) this.release();
  }

  release(): void {
    this.pointerId = null;
    this.set(0, 0);
  }

  get active(): boolean {
    return this.pointerId !== null;
  }

  private onDown(event: PointerEvent): void {
    if (this.disabled || this.pointerId !== null) return;
    event.preventDefault();
    this.pointerId = event.pointerId;
    try {
      this.element.setPointerCapture(event.pointerId);
    } catch {
      // Synthetic events without an active pointer cannot be captured; the pad still follows moves.
    }
    this.follow(event);
  }

  private onMove(event: PointerEvent): void {
    if (event.pointerId !== this.pointerId) return;
    event.preventDefault();
    this.follow(event);
  }

  private onUp(event: PointerEvent): void {
    if (event.pointerId !== this.pointerId) return;
    this.release();
  }

  private follow(event: PointerEvent): void {
    const rect = this.element.getBoundingClientRect();
    const radius = Math.min(rect.width, rect.height) / 2 - 4;
    let x = (event.clientX - (rect.left + rect.width / 2)) / radius;
    let y = -(event.clientY - (rect.top + rect.height / 2)) / radius;
    const length = Math.hypot(x, y);
    if (length > 1) {
      x /= length;
      y /= length;
    }
    this.set(x, y);
  }

  private set(x: number, y: number): void {
    this.x = x;
    this.y = y;
    const rect = this.element.getBoundingClientRect();
    const radius = Math.min(rect.width, rect.height) / 2 - 4;
    this.knob.style.transform = `translate(-50%, -50%) translate(${x * radius}px, ${-y * radius}px)`;
    this.element.setAttribute("aria-valuetext", `${x.toFixed(2)}, ${y.toFixed(2)}`);
    this.onChange?.();
  }
}
