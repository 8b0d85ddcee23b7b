// An orbit camera about its lookat point: drags turn it about the scene's up direction and
// its own right axis (a turntable: no roll), the wheel or a pinch moves it nearer, and a
// right- or shift-drag pans eye and lookat together.

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const add = (a, b) => [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => scale(a, 1 / Math.hypot(a[0], a[1], a[2]));

// Rodrigues' rotation of v about the unit axis k by angle a.
function rotate(v, k, a) {
  const c = Math.cos(a), s = Math.sin(a);
  return add(add(scale(v, c), scale(cross(k, v), s)), scale(k, dot(k, v) * (1 - c)));
}

export class OrbitCamera {
  constructor(state) {
    this.eye = [...state.eye];
    this.lookat = [...state.lookat];
    this.up = norm(state.up);
    this.fov = state.fov ?? null;
    this.height = state.height ?? null;
  }

  state() {
    const s = { eye: this.eye, lookat: this.lookat, up: this.up };
    if (this.fov !== null) s.fov = this.fov;
    if (this.height !== null) s.height = this.height;
    return s;
  }

  // Turns by dx, dy pixels of a view `pixels` high.
  orbit(dx, dy, pixels) {
    const k = Math.PI / Math.max(pixels, 1);
    let d = sub(this.eye, this.lookat);
    d = rotate(d, this.up, -dx * k);
    const right = norm(cross(d, this.up));
    const turned = rotate(d, right, -dy * k);
    // Stop short of the poles, where the turntable's up would flip.
    if (Math.abs(dot(norm(turned), this.up)) < 0.995) d = turned;
    this.eye = add(this.lookat, d);
  }

  // Moves towards the lookat point by the factor e^(-amount).
  zoom(amount) {
    if (this.height !== null) {
      this.height *= Math.exp(-amount);
      return;
    }
    const d = sub(this.eye, this.lookat);
    this.eye = add(this.lookat, scale(d, Math.exp(-amount)));
  }

  // Slides eye and lookat by dx, dy pixels of a view `pixels` high.
  pan(dx, dy, pixels) {
    const d = sub(this.eye, this.lookat);
    const distance = Math.hypot(d[0], d[1], d[2]);
    const span = this.height !== null ? this.height : 2 * distance * Math.tan((this.fov * Math.PI) / 360);
    const perPixel = span / Math.max(pixels, 1);
    const right = norm(cross(scale(d, -1), this.up));
    const upOnScreen = norm(cross(right, scale(d, -1)));
    const shift = add(scale(right, -dx * perPixel), scale(upOnScreen, dy * perPixel));
    this.eye = add(this.eye, shift);
    this.lookat = add(this.lookat, shift);
  }
}
