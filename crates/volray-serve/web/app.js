// The page: one WebSocket to the server, the rendered frames drawn to fill the view, the
// camera moved by mouse and touch, and the controls of the scene's first volume. Every
// change sends the whole view; the server renders its draft and, once the user lets go, the
// final frame, cancelling what a newer view makes stale.

import { OrbitCamera } from "./camera.js";
import { TransferEditor } from "./transfer.js";

const $ = (id) => document.getElementById(id);
const canvas = $("frame");
const ctx = canvas.getContext("2d");
const statusLine = $("status");

// What tests and curious users can read: frame counts, the last frame, latencies.
const stats = (window.volray = {
  connected: false,
  hello: null,
  frames: 0,
  drafts: 0,
  finals: 0,
  last: null,
  lastFinal: null, // { seq, png: Uint8Array }
  latencies: [], // ms from the first input a view carries to the view's first frame
  draftMs: [], // render times of the drafts
  errors: [],
  closed: null,
  seq: 0,
});

let socket = null;
let camera = null;
let editor = null;
let colormap = null; // null: the scene's colormap
let seq = 0;
const sentAt = new Map();
let firstSeen = 0; // the newest seq that has shown a frame
let dragging = false;
let pendingSend = null;

function connect() {
  const token = new URLSearchParams(location.search).get("token");
  const url = `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws${token ? `?token=${encodeURIComponent(token)}` : ""}`;
  socket = new WebSocket(url);
  socket.binaryType = "arraybuffer";
  socket.onopen = () => { stats.connected = true; };
  socket.onmessage = (e) => (typeof e.data === "string" ? onText(JSON.parse(e.data)) : onFrame(e.data));
  socket.onclose = (e) => {
    stats.connected = false;
    stats.closed = { code: e.code, reason: e.reason };
    showError(`disconnected${e.reason ? `: ${e.reason}` : ""} (reload to reconnect)`);
  };
}

function showError(message) {
  stats.errors.push(message);
  statusLine.textContent = message;
  statusLine.classList.add("error");
}

function onText(m) {
  switch (m.type) {
    case "hello": return start(m);
    case "preset":
      colormap = m.colormap;
      editor.setPoints(m.colormap);
      return sendView(false);
    case "scene": return download(m.text);
    case "error":
      stats.lastError = m;
      return showError(m.message);
  }
}

function start(hello) {
  stats.hello = hello;
  $("scene-name").textContent = hello.scene;
  camera = new OrbitCamera(hello.camera);
  const v = hello.volume;
  editor = new TransferEditor($("tf"), $("point-color"), (interactive) => {
    colormap = editor.points.map((p) => [...p]);
    sendView(interactive);
  });
  stats.editor = editor;
  stats.camera = camera;
  if (v) {
    editor.setPoints(v.colormap, v.range, v.histogram);
    $("mode").value = v.mode;
    $("shading").value = v.shading;
    $("step").value = v.step ?? 0.5;
    $("step-value").textContent = (v.step ?? 0.5).toFixed(2);
    for (const name of hello.presets) {
      const o = document.createElement("option");
      o.value = o.textContent = name;
      $("preset").append(o);
    }
  } else {
    $("transfer").hidden = true;
    $("render").hidden = true;
  }
  $("shadows").disabled = $("shading").value !== "phong-shadowed";
  bindControls();
  bindPointer();
  new ResizeObserver(() => sendView(false)).observe($("view"));
}

// The full-quality size: the view's CSS pixels, within the server's limits.
function viewSize() {
  const r = $("view").getBoundingClientRect();
  const lim = stats.hello.limits;
  let w = Math.max(1, Math.round(r.width)), h = Math.max(1, Math.round(r.height));
  const s = Math.min(1, lim.max_side / Math.max(w, h), Math.sqrt(lim.max_pixels / (w * h)));
  return [Math.max(1, Math.floor(w * s)), Math.max(1, Math.floor(h * s))];
}

// The whole view as the server takes it; a setting the user has not touched is left out.
function view() {
  const [width, height] = viewSize();
  const volume = {};
  if (stats.hello.volume) {
    if (colormap) volume.colormap = colormap;
    for (const [key, id] of [["mode", "mode"], ["shading", "shading"], ["shadows", "shadows"]]) {
      if ($(id).dataset.touched) volume[key] = $(id).value;
    }
    // Shadow rays belong to shadowed Phong only: with another shading the scene's own key
    // (if any) is dropped rather than refused.
    if ($("shading").value !== "phong-shadowed") {
      if ($("shadows").dataset.touched || $("shading").dataset.touched) volume.shadows = "default";
    }
    if ($("step").dataset.touched) volume.step = Number($("step").value);
    if ($("clip-axis").dataset.touched) {
      volume.clip = { axis: $("clip-axis").value, position: Number($("clip-position").value), flip: $("clip-flip").checked };
    }
  }
  return { width, height, camera: camera.state(), volume };
}

// Sends the view at most once per animation frame (the newest wins).
function sendView(interactive) {
  if (!socket || socket.readyState !== WebSocket.OPEN || !camera) return;
  const queued = pendingSend !== null;
  // Latency counts from the first input the view carries, not from its sending.
  pendingSend = { interactive, since: queued ? pendingSend.since : performance.now() };
  if (queued) return;
  requestAnimationFrame(() => {
    const { interactive: i, since } = pendingSend;
    pendingSend = null;
    seq += 1;
    stats.seq = seq;
    sentAt.set(seq, since);
    socket.send(JSON.stringify({ type: "view", seq, interactive: i, ...view() }));
  });
}

async function onFrame(buffer) {
  const len = new DataView(buffer).getUint32(0, true);
  const header = JSON.parse(new TextDecoder().decode(new Uint8Array(buffer, 4, len)));
  const bytes = new Uint8Array(buffer, 4 + len);
  // A frame of a view older than one already shown is stale: drop it.
  if (header.seq < firstSeen) return;
  if (header.seq > firstSeen) {
    firstSeen = header.seq;
    // The oldest input this frame answers: views that a newer one replaced before they were
    // rendered count from their own input, so the figure is what the user waited.
    let t;
    for (const [k, since] of sentAt) if (k <= header.seq && (t === undefined || since < t)) t = since;
    if (t !== undefined) stats.latencies.push(performance.now() - t);
    for (const k of sentAt.keys()) if (k <= header.seq) sentAt.delete(k);
  }
  const blob = new Blob([bytes], { type: header.format === "png" ? "image/png" : "image/jpeg" });
  const bitmap = await createImageBitmap(blob);
  const [w, h] = viewSize();
  if (canvas.width !== w || canvas.height !== h) {
    canvas.width = w;
    canvas.height = h;
  }
  ctx.imageSmoothingEnabled = true;
  ctx.drawImage(bitmap, 0, 0, canvas.width, canvas.height);
  bitmap.close();
  stats.frames += 1;
  if (stats.frames === 1) stats.firstFrameAt = performance.now();
  if (header.quality === "draft") {
    stats.drafts += 1;
    stats.draftMs.push(header.render_ms);
    stats.lastDraft = header;
  }
  if (header.quality === "final") {
    stats.finals += 1;
    stats.lastFinal = { seq: header.seq, png: bytes.slice() };
  }
  stats.last = header;
  const msps = header.render_ms > 0 ? header.samples / header.render_ms / 1e3 : 0;
  statusLine.classList.remove("error");
  statusLine.textContent =
    `${header.quality} ${header.width}×${header.height} · render ${header.render_ms.toFixed(1)} ms · ` +
    `encode ${header.encode_ms.toFixed(1)} ms` + (msps > 0 ? ` · ${msps.toFixed(1)} M samples/s` : "") +
    (header.spp > 1 ? ` · ${header.spp} spp` : "");
}

function bindControls() {
  for (const id of ["mode", "shading", "shadows", "clip-axis"]) {
    $(id).addEventListener("change", () => {
      $(id).dataset.touched = "1";
      $("shadows").disabled = $("shading").value !== "phong-shadowed";
      sendView(false);
    });
  }
  $("step").addEventListener("input", () => {
    $("step").dataset.touched = "1";
    $("step-value").textContent = Number($("step").value).toFixed(2);
    sendView(true);
  });
  $("step").addEventListener("change", () => sendView(false));
  $("clip-position").addEventListener("input", () => { $("clip-axis").dataset.touched = "1"; sendView(true); });
  $("clip-position").addEventListener("change", () => sendView(false));
  $("clip-flip").addEventListener("change", () => { $("clip-axis").dataset.touched = "1"; sendView(false); });
  $("preset").addEventListener("change", () => {
    const name = $("preset").value;
    if (name) socket.send(JSON.stringify({ type: "preset", name }));
  });
  $("save").addEventListener("click", () => {
    seq += 1;
    socket.send(JSON.stringify({ type: "save", seq, interactive: false, ...view() }));
  });
}

function download(text) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(new Blob([text], { type: "application/toml" }));
  a.download = (stats.hello.scene || "scene.toml").replace(/(\.toml)?$/, ".view.toml");
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

function bindPointer() {
  const el = $("view");
  const pointers = new Map();
  let pinch = null;
  el.addEventListener("contextmenu", (e) => e.preventDefault());
  el.addEventListener("pointerdown", (e) => {
    el.setPointerCapture(e.pointerId);
    pointers.set(e.pointerId, { x: e.clientX, y: e.clientY, pan: e.button === 2 || e.shiftKey });
    dragging = true;
    el.classList.add("dragging");
  });
  el.addEventListener("pointermove", (e) => {
    const p = pointers.get(e.pointerId);
    if (!p) return;
    const h = el.getBoundingClientRect().height;
    if (pointers.size === 2) {
      const [a, b] = [...pointers.values()];
      const before = Math.hypot(a.x - b.x, a.y - b.y);
      p.x = e.clientX; p.y = e.clientY;
      const after = Math.hypot(a.x - b.x, a.y - b.y);
      const mid = [(a.x + b.x) / 2, (a.y + b.y) / 2];
      if (pinch) camera.pan(mid[0] - pinch[0], mid[1] - pinch[1], h);
      pinch = mid;
      if (before > 0) camera.zoom(Math.log(after / before));
    } else {
      const dx = e.clientX - p.x, dy = e.clientY - p.y;
      p.x = e.clientX; p.y = e.clientY;
      if (p.pan) camera.pan(dx, dy, h); else camera.orbit(dx, dy, h);
    }
    sendView(true);
  });
  const end = (e) => {
    if (!pointers.delete(e.pointerId)) return;
    pinch = null;
    if (pointers.size === 0) {
      dragging = false;
      el.classList.remove("dragging");
      sendView(false);
    }
  };
  el.addEventListener("pointerup", end);
  el.addEventListener("pointercancel", end);
  let wheelTimer = null;
  el.addEventListener("wheel", (e) => {
    e.preventDefault();
    camera.zoom(-e.deltaY * 0.0015);
    sendView(true);
    clearTimeout(wheelTimer);
    wheelTimer = setTimeout(() => sendView(false), 200);
  }, { passive: false });
}

connect();
