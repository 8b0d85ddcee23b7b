// The transfer-function editor: the volume's histogram (log counts) behind the opacity
// curve of the control points, the colour ramp below. Points are volray's own:
// [value, r, g, b, attenuation] with linear RGB and attenuation per world unit.

const RAMP = 18; // height of the colour ramp, pixels
const RADIUS = 5;

export const linearToSrgb = (c) => {
  const x = Math.min(Math.max(c, 0), 1);
  return x <= 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055;
};
export const srgbToLinear = (c) => (c <= 0.04045 ? c / 12.92 : Math.pow((c + 0.055) / 1.055, 2.4));

export class TransferEditor {
  constructor(canvas, colorInput, onChange) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.colorInput = colorInput;
    this.onChange = onChange; // (interactive: bool) => void
    this.points = [];
    this.range = [0, 1];
    this.histogram = [];
    this.top = 1;
    this.selected = -1;
    this.dragging = -1;
    canvas.addEventListener("pointerdown", (e) => this.down(e));
    canvas.addEventListener("pointermove", (e) => this.move(e));
    canvas.addEventListener("pointerup", (e) => this.up(e));
    canvas.addEventListener("dblclick", (e) => this.addPoint(e));
    canvas.addEventListener("contextmenu", (e) => { e.preventDefault(); this.removeAt(e); });
    colorInput.addEventListener("input", () => this.recolor(false));
  }

  // A new set of points; the vertical scale fits their largest attenuation.
  setPoints(points, range, histogram) {
    this.points = points.map((p) => [...p]).sort((a, b) => a[0] - b[0]);
    if (range) this.range = range[1] > range[0] ? range : [range[0], range[0] + 1];
    if (histogram) this.histogram = histogram;
    this.top = Math.max(1e-6, ...this.points.map((p) => p[4])) * 1.25;
    this.selected = Math.min(this.selected, this.points.length - 1);
    this.draw();
  }

  geometry() {
    return { w: this.canvas.width, h: this.canvas.height - RAMP };
  }
  toCanvas(p) {
    const { w, h } = this.geometry();
    const [lo, hi] = this.range;
    return [((p[0] - lo) / (hi - lo)) * w, h - (p[4] / this.top) * (h - RADIUS * 2) - RADIUS];
  }
  fromCanvas(x, y) {
    const { w, h } = this.geometry();
    const [lo, hi] = this.range;
    const value = lo + (Math.min(Math.max(x, 0), w) / w) * (hi - lo);
    const att = Math.max(0, ((h - RADIUS - y) / (h - RADIUS * 2)) * this.top);
    return [value, att];
  }
  local(e) {
    const r = this.canvas.getBoundingClientRect();
    return [((e.clientX - r.left) * this.canvas.width) / r.width, ((e.clientY - r.top) * this.canvas.height) / r.height];
  }
  hit(x, y) {
    let best = -1, bestD = 9 * RADIUS * RADIUS;
    this.points.forEach((p, i) => {
      const [px, py] = this.toCanvas(p);
      const d = (px - x) ** 2 + (py - y) ** 2;
      if (d < bestD) { best = i; bestD = d; }
    });
    return best;
  }

  down(e) {
    if (e.button !== 0) return;
    const [x, y] = this.local(e);
    const i = this.hit(x, y);
    if (i < 0) return;
    this.selected = i;
    this.dragging = i;
    this.showColor();
    this.canvas.setPointerCapture(e.pointerId);
    this.draw();
  }
  move(e) {
    if (this.dragging < 0) return;
    const [x, y] = this.local(e);
    const [value, att] = this.fromCanvas(x, y);
    const p = this.points[this.dragging];
    p[0] = value;
    p[4] = att;
    this.resort(p);
    this.draw();
    this.onChange(true);
  }
  up(e) {
    if (this.dragging < 0) return;
    this.dragging = -1;
    this.canvas.releasePointerCapture(e.pointerId);
    this.onChange(false);
  }
  resort(p) {
    this.points.sort((a, b) => a[0] - b[0]);
    const i = this.points.indexOf(p);
    if (this.dragging >= 0) this.dragging = i;
    this.selected = i;
  }
  addPoint(e) {
    const [x, y] = this.local(e);
    if (this.hit(x, y) >= 0) return;
    const [value, att] = this.fromCanvas(x, y);
    const c = this.colorAt(value);
    const p = [value, c[0], c[1], c[2], att];
    this.points.push(p);
    this.resort(p);
    this.showColor();
    this.draw();
    this.onChange(false);
  }
  removeAt(e) {
    const [x, y] = this.local(e);
    const i = this.hit(x, y);
    if (i < 0 || this.points.length <= 1) return;
    this.points.splice(i, 1);
    this.selected = -1;
    this.draw();
    this.onChange(false);
  }
  showColor() {
    const p = this.points[this.selected];
    if (!p) return;
    const hex = (c) => Math.round(linearToSrgb(c) * 255).toString(16).padStart(2, "0");
    this.colorInput.value = `#${hex(p[1])}${hex(p[2])}${hex(p[3])}`;
  }
  recolor(interactive) {
    const p = this.points[this.selected];
    if (!p) return;
    const v = this.colorInput.value;
    for (let k = 0; k < 3; k++) p[1 + k] = srgbToLinear(parseInt(v.slice(1 + 2 * k, 3 + 2 * k), 16) / 255);
    this.draw();
    this.onChange(interactive);
  }
  // The colour the points give at `value` (piecewise linear, clamped at the ends).
  colorAt(value) {
    const ps = this.points;
    if (ps.length === 0) return [1, 1, 1];
    if (value <= ps[0][0]) return ps[0].slice(1, 4);
    for (let i = 1; i < ps.length; i++) {
      if (value <= ps[i][0]) {
        const t = (value - ps[i - 1][0]) / Math.max(ps[i][0] - ps[i - 1][0], 1e-30);
        return [1, 2, 3].map((k) => ps[i - 1][k] + t * (ps[i][k] - ps[i - 1][k]));
      }
    }
    return ps[ps.length - 1].slice(1, 4);
  }

  draw() {
    const { ctx } = this;
    const { w, h } = this.geometry();
    ctx.clearRect(0, 0, this.canvas.width, this.canvas.height);
    const n = this.histogram.length;
    if (n > 0) {
      const top = Math.log1p(Math.max(...this.histogram));
      ctx.fillStyle = "#3a3a48";
      this.histogram.forEach((c, i) => {
        const bh = top > 0 ? (Math.log1p(c) / top) * h : 0;
        ctx.fillRect((i / n) * w, h - bh, w / n + 0.5, bh);
      });
    }
    for (let x = 0; x < w; x++) {
      const [lo, hi] = this.range;
      const c = this.colorAt(lo + ((x + 0.5) / w) * (hi - lo)).map((v) => Math.round(linearToSrgb(v) * 255));
      ctx.fillStyle = `rgb(${c[0]},${c[1]},${c[2]})`;
      ctx.fillRect(x, h, 1, RAMP);
    }
    ctx.strokeStyle = "#e8e8e8";
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    this.points.forEach((p, i) => {
      const [x, y] = this.toCanvas(p);
      if (i === 0) ctx.moveTo(0, y);
      ctx.lineTo(x, y);
      if (i === this.points.length - 1) ctx.lineTo(w, y);
    });
    ctx.stroke();
    this.points.forEach((p, i) => {
      const [x, y] = this.toCanvas(p);
      const c = p.slice(1, 4).map((v) => Math.round(linearToSrgb(v) * 255));
      ctx.fillStyle = `rgb(${c[0]},${c[1]},${c[2]})`;
      ctx.strokeStyle = i === this.selected ? "#ffd54a" : "#fff";
      ctx.lineWidth = i === this.selected ? 2.5 : 1;
      ctx.beginPath();
      ctx.arc(x, y, RADIUS, 0, 2 * Math.PI);
      ctx.fill();
      ctx.stroke();
    });
  }

  // The points' canvas positions, for tests and for keyboard users' tools.
  handles() {
    const r = this.canvas.getBoundingClientRect();
    return this.points.map((p) => {
      const [x, y] = this.toCanvas(p);
      return [r.left + (x * r.width) / this.canvas.width, r.top + (y * r.height) / this.canvas.height];
    });
  }
}
