// motionfx studio: the page. Plain JavaScript, no framework, no network beyond the studio.
// The document lives here as JSON; every edit sends all of it to the server, which merges it
// into the YAML it read (comments kept), loads it with the real loader and renders the frame.
"use strict";

const TOKEN = new URLSearchParams(location.search).get("token") || "";
const S = {
  doc: null, schema: null, state: null, sel: { layer: 0, key: 0 }, frame: 0, info: null,
  tool: "select", arrows: false, longest: 640, beside: "", playing: false,
  gen: 0, inflight: false, dirty: false, pending: [],   // pending: times of edits not yet shown
  besideGen: 0, besideBusy: false, besideDirty: false,
  latencies: [], previews: 0, polygon: null,
  // undo: the document as JSON text after each finished edit (a drag, a field's change, a
  // keyframe added ...): `committed` is the current one, `history` those before, `future`
  // those undone
  committed: "", history: [], future: [], gestures: new Set(),
};
const MAX_UNDO = 200;
window.studio = S;  // for the tests and the benchmark

const $ = (id) => document.getElementById(id);
const el = (tag, attrs = {}, ...kids) => {
  const node = tag.startsWith("svg:")
    ? document.createElementNS("http://www.w3.org/2000/svg", tag.slice(4))
    : document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "text") node.textContent = v; else node.setAttribute(k, v);
  }
  for (const kid of kids) node.append(kid);
  return node;
};
const round = (v, digits = 2) => Math.round(v * 10 ** digits) / 10 ** digits;
const clone = (v) => (v === undefined ? undefined : JSON.parse(JSON.stringify(v)));

async function api(path, options = {}) {
  options.headers = Object.assign({ "X-Studio-Token": TOKEN }, options.headers || {});
  if (options.json !== undefined) {
    options.method = options.method || "POST";
    options.body = JSON.stringify(options.json);
    options.headers["Content-Type"] = "application/json";
    delete options.json;
  }
  return fetch(path, options);
}

// ---- the document: paths, layers, keyframes ------------------------------------------------
function pathText(path) {
  return path.map((p, i) => (typeof p === "number" ? `[${p}]` : (i ? "." : "") + p)).join("");
}
function getAt(obj, path) {
  for (const p of path) { if (obj === null || obj === undefined) return undefined; obj = obj[p]; }
  return obj;
}
function setAt(obj, path, value) {
  for (let i = 0; i < path.length - 1; i++) {
    const p = path[i];
    if (obj[p] === null || obj[p] === undefined || typeof obj[p] !== "object") obj[p] = {};
    obj = obj[p];
  }
  const last = path[path.length - 1];
  if (value === undefined) {
    if (Array.isArray(obj)) obj.splice(last, 1); else delete obj[last];
  } else obj[last] = value;
}
const layered = () => Array.isArray(S.doc.layers);
const layerPath = (li) => (layered() ? ["layers", li] : []);
const framesPath = (li) => [...layerPath(li), "frames"];
const frames = (li) => getAt(S.doc, framesPath(li)) || [];
const layerCount = () => (layered() ? S.doc.layers.length : 1);
function keyframe(li, ki, create = false) {
  const list = frames(li);
  if (create && (list[ki] === null || typeof list[ki] !== "object")) list[ki] = {};
  return list[ki];
}
function refSize() {
  const r = S.doc.reference_size;
  return Array.isArray(r) && r.length === 2 ? r : S.state.image.size;
}

// ---- coordinates: the preset's reference pixels (y up) <-> the displayed image -------------
function view() {
  const [W, H] = refSize();
  const img = $("base");
  const w = img.naturalWidth || 1, h = img.naturalHeight || 1;
  return {
    w, h, sx: w / W, sy: h / H,
    X: (x) => x * (w / W), Y: (y) => h - 1 - y * (h / H),
    x: (X) => X / (w / W), y: (Y) => (h - 1 - Y) / (h / H),
  };
}

// ---- edits -> previews: one request in flight, the latest state sent next, stale dropped ----
function edited() {
  if (!S.gestures.size) record();
  S.pending.push(performance.now());
  S.dirty = true;
  S.besideDirty = true;
  pump();
  pumpBeside();
}

async function pump() {
  if (S.inflight || !S.dirty) return;
  S.dirty = false;
  S.inflight = true;
  const covered = S.pending.length;
  const gen = ++S.gen;
  try {
    const response = await api("api/preview", {
      json: { doc: S.doc, frame: S.frame, longest: S.longest, channel: "main", gen, encoding: "rgba" },
    });
    if (response.status === 200) {
      // raw RGBA pixels put on a canvas: no image codec on either side of the wire
      S.info = JSON.parse(response.headers.get("X-Studio-Info"));
      const [w, h] = S.info.size;
      const canvas = $("preview");
      if (canvas.width !== w || canvas.height !== h) { canvas.width = w; canvas.height = h; }
      const ctx = canvas.getContext("2d");
      if (S.info.encoding === "rgba") {
        const pixels = new Uint8ClampedArray(await response.arrayBuffer());
        ctx.putImageData(new ImageData(pixels, w, h), 0, 0);
      } else {
        ctx.drawImage(await createImageBitmap(await response.blob()), 0, 0);
      }
      const now = performance.now();
      for (const t of S.pending.splice(0, covered)) S.latencies.push(now - t);
      S.serverMs = S.serverMs || [];
      S.serverMs.push(S.info.render_ms);
      S.totalMs = S.totalMs || [];
      S.totalMs.push(S.info.server_ms);
      S.previews++;
      $("frameno").textContent = String(S.frame);
      $("latency").textContent = `${Math.round(S.latencies[S.latencies.length - 1] || 0)} ms`;
      showErrors(null);
      drawTimeline();
      drawMarks();
    } else if (response.status !== 204) {
      const body = await response.json().catch(() => ({ error: response.statusText }));
      S.pending.splice(0, covered);
      showErrors(body.error || JSON.stringify(body));
    }
  } catch (err) {
    showErrors(String(err));
  } finally {
    S.inflight = false;
    if (S.dirty) pump();
    else if (S.playing) schedulePlay();
  }
}

async function pumpBeside() {
  if (!S.beside || S.besideBusy || !S.besideDirty) return;
  S.besideDirty = false;
  S.besideBusy = true;
  const gen = ++S.besideGen;
  try {
    const response = await api("api/preview", {
      json: { doc: S.doc, frame: S.frame, longest: S.longest, method: S.beside, channel: "beside", gen },
    });
    if (response.status === 200) {
      $("besideimg").src = URL.createObjectURL(await response.blob());
      $("besidecap").textContent = `${S.beside}: frame ${S.frame}`;
    }
  } finally {
    S.besideBusy = false;
    if (S.besideDirty) pumpBeside();
  }
}

function showErrors(message) {
  document.querySelectorAll(".fielderror").forEach((n) => n.remove());
  $("error").textContent = message || "";
  if (!message) return;
  const match = /field '([^']+)'/.exec(message);
  if (!match) return;
  let field = match[1];
  // the nearest field of the panel the error names (frames[1].x.u1, then frames[1].x, ...)
  while (field) {
    const input = document.querySelector(`[data-path="${CSS.escape(field)}"]`);
    if (input) {
      input.closest(".row, fieldset").append(el("span", { class: "fielderror", text: message }));
      return;
    }
    field = field.replace(/(\.[^.[\]]+|\[\d+\])$/, "");
    if (!/[.[]/.test(field) && !document.querySelector(`[data-path="${CSS.escape(field)}"]`)) break;
  }
}

// ---- undo / redo (Ctrl-Z, Ctrl-Shift-Z or Ctrl-Y) -------------------------------------------
// One step per finished edit: a drag is one (from pointer down to up), typing in a number
// field is one (until the field's change), every other edit is one.
function record() {
  const now = JSON.stringify(S.doc);
  if (now === S.committed) return;
  S.history.push(S.committed);
  if (S.history.length > MAX_UNDO) S.history.shift();
  S.committed = now;
  S.future = [];
  undoButtons();
}
// a gesture ("drag", "typing") under way: its edits are one step, recorded when all end
function beginGesture(kind) { S.gestures.add(kind); }
function endGesture(kind) {
  S.gestures.delete(kind);
  if (!S.gestures.size) record();
}
function undo() {
  if (S.gestures.has("drag")) return;
  endGesture("typing");
  record();
  if (!S.history.length) return;
  S.future.push(S.committed);
  restore(S.history.pop());
}
function redo() {
  if (S.gestures.has("drag")) return;
  endGesture("typing");
  if (!S.future.length) return;
  S.history.push(S.committed);
  restore(S.future.pop());
}
function restore(text) {
  S.committed = text;
  S.doc = JSON.parse(text);
  S.polygon = null;
  const li = Math.min(S.sel.layer, layerCount() - 1);
  S.sel = { layer: li, key: Math.max(0, Math.min(S.sel.key, frames(li).length - 1)) };
  buildPanel(); drawTimeline(); drawMarks(); undoButtons();
  edited();
}
function undoButtons() {
  $("undo").disabled = !S.history.length;
  $("redo").disabled = !S.future.length;
}
function undoKeys(ev) {
  if (!(ev.ctrlKey || ev.metaKey) || ev.altKey) return;
  const key = ev.key.toLowerCase();
  if (key !== "z" && key !== "y") return;
  const t = ev.target;
  // typing in a text or number field: the field's own undo of its text
  if (t && t.tagName === "INPUT" && (t.type === "text" || t.type === "number")) return;
  ev.preventDefault();
  if (key === "y" || ev.shiftKey) redo(); else undo();
}

// ---- play ------------------------------------------------------------------------------------
function schedulePlay() {
  const fps = Number(S.doc.fps) || 12;
  const n = S.info ? S.info.frames : 1;
  const wait = Math.max(0, 1000 / fps - (performance.now() - (S.lastTick || 0)));
  clearTimeout(S.playTimer);
  S.playTimer = setTimeout(() => {
    if (!S.playing) return;
    S.lastTick = performance.now();
    setFrame((S.frame + 1) % n);
  }, wait);
}
function setFrame(k) {
  S.frame = k;
  $("scrub").value = String(k);
  drawTimeline();
  S.dirty = true;
  S.besideDirty = true;
  pump();
  pumpBeside();
}

// ---- the timeline ----------------------------------------------------------------------------
function drawTimeline() {
  const box = $("timeline");
  box.replaceChildren();
  if (!S.info) return;
  const n = S.info.frames;
  $("scrub").max = String(n - 1);
  const width = box.clientWidth || 600;
  const xOf = (f) => (n > 1 ? (f / (n - 1)) * (width - 12) + 6 : 6);
  S.info.layers.forEach((layer, li) => {
    const track = el("div", { class: "track", "data-layer": String(li) });
    track.append(el("span", { class: "label", text: layer.name || "frames" }));
    layer.keyframes.forEach((key, ki) => {
      const m = el("div", {
        class: "marker" + (li === S.sel.layer && ki === S.sel.key ? " selected" : ""),
        title: `keyframe ${ki}: frame ${key.frame}, ease ${key.ease}`,
        "data-layer": String(li), "data-key": String(ki), "data-frame": String(key.frame),
      });
      m.style.left = `${xOf(key.frame)}px`;
      m.addEventListener("pointerdown", (ev) => dragMarker(ev, m, li, ki, xOf, width, n));
      track.append(m);
    });
    box.append(track);
  });
  const cursor = el("div", { class: "cursor" });
  cursor.style.left = `${xOf(S.frame)}px`;
  box.append(cursor);
}

// Follow the pointer until it is released: move(e) on every move, then done() once.
function followPointer(move, done) {
  const up = () => {
    window.removeEventListener("pointermove", move);
    window.removeEventListener("pointerup", up);
    done();
  };
  window.addEventListener("pointermove", move);
  window.addEventListener("pointerup", up);
}

function dragMarker(ev, marker, li, ki, xOf, width, n) {
  ev.preventDefault();
  select(li, ki);
  if (ki === 0) return;  // the first keyframe is frame 0
  const startX = ev.clientX, start = Number(marker.dataset.frame);
  let frame = start;
  const move = (e) => {
    frame = Math.max(1, Math.round(start + ((e.clientX - startX) / (width - 12)) * (n - 1)));
    marker.style.left = `${xOf(frame)}px`;
  };
  followPointer(move, () => {
    if (frame !== start) retime(li, ki, frame);
  });
}

// Keyframe ki of layer li to output frame `frame`: an `at:` time; the previous keyframe's tween
// goes (the loader wants one of them) and the next keyframe keeps its own time.
function retime(li, ki, frame) {
  const fps = Number(S.doc.fps);
  const positions = S.info.layers[li].keyframes.map((k) => k.frame);
  const list = frames(li);
  if (ki + 1 < list.length) {
    const next = keyframe(li, ki + 1, true);
    if (next.at === undefined) next.at = round(positions[ki + 1] / fps, 6);
  }
  const key = keyframe(li, ki, true);
  key.at = round(frame / fps, 6);
  const prev = keyframe(li, ki - 1, true);
  delete prev.tween;
  buildPanel();
  edited();
}

async function addKeyframe() {
  if (!S.info) return;
  // the frame under the cursor first (its flows are what the new keyframe holds)
  for (let i = 0; i < 250 && (S.info.frame !== S.frame || S.inflight || S.dirty); i++) {
    await new Promise((done) => setTimeout(done, 20));
  }
  const li = S.sel.layer, fps = Number(S.doc.fps);
  const positions = S.info.layers[li].keyframes.map((k) => k.frame);
  const f = S.frame;
  if (f === 0 || positions.includes(f)) { select(li, Math.max(0, positions.indexOf(f))); return; }
  let j = positions.findIndex((p) => p > f);
  if (j < 0) j = positions.length;
  const list = frames(li);
  const before = keyframe(li, j - 1, true);
  // the new keyframe holds the motion the schedule has at this frame (the flows of the frame
  // shown, back at the reference size): this frame looks the same until it is edited
  const fresh = S.info.frame === f ? heldMotion(S.info.flows[li]) : clone(before) || {};
  delete fresh.tween; delete fresh.at; delete fresh.ease;
  fresh.at = round(f / fps, 6);
  if (j < list.length) {
    const next = keyframe(li, j, true);
    if (next.at === undefined) next.at = round(positions[j] / fps, 6);
  } else if (before.tween !== undefined) {
    fresh.tween = before.tween;  // the loop back to the first keyframe keeps its length
  }
  delete before.tween;
  list.splice(j, 0, fresh);
  select(li, j);
  edited();
}

function heldMotion(flow) {
  const [W, H] = refSize();
  const [w, h] = S.info.size;
  const axis = (f, scale, names) => {
    if (!f) return undefined;
    const u0 = f.offset * scale;
    if (Math.abs(f.slope) < 1e-12) return Math.abs(u0) < 1e-12 ? undefined : { [names[0]]: round(u0, 4) };
    return { [names[1]]: round(f.slope, 6), [names[2]]: round(-u0 / f.slope, 2) };
  };
  const key = {};
  const x = axis(flow && flow.x, W / w, ["u0", "u1", "x_U"]);
  const y = axis(flow && flow.y, H / h, ["v0", "v2", "y_V"]);
  if (x) key.x = x;
  if (y) key.y = y;
  return key;
}

function deleteKeyframe() {
  const { layer: li, key: ki } = S.sel;
  const list = frames(li);
  if (list.length < 2) { showErrors("a schedule keeps at least one keyframe"); return; }
  list.splice(ki, 1);
  if (ki === 0 && list[0] && typeof list[0] === "object") delete list[0].at;
  select(li, Math.max(0, ki - 1));
  edited();
}

function select(li, ki) {
  S.sel = { layer: li, key: ki };
  buildPanel();
  drawTimeline();
  drawMarks();
}

// ---- marks: fixed points, regions, flow arrows -----------------------------------------------
function drawMarks() {
  const svg = $("marks");
  const v = view();
  svg.setAttribute("width", v.w); svg.setAttribute("height", v.h);
  svg.setAttribute("viewBox", `0 0 ${v.w} ${v.h}`);
  svg.replaceChildren();
  for (let li = 0; li < layerCount(); li++) {
    const region = getAt(S.doc, [...layerPath(li), "region"]);
    if (region) svg.append(regionShape(region, v, li !== S.sel.layer, li));
  }
  if (S.polygon) {
    svg.append(el("svg:polyline", {
      class: "region", points: S.polygon.map(([x, y]) => `${v.X(x)},${v.Y(y)}`).join(" "),
    }));
  }
  const key = keyframe(S.sel.layer, S.sel.key) || {};
  const xU = key.x && typeof key.x.x_U === "number" ? key.x.x_U : null;
  const yV = key.y && typeof key.y.y_V === "number" ? key.y.y_V : null;
  if (xU !== null || yV !== null) {
    const cx = xU !== null ? v.X(xU) : v.w / 2, cy = yV !== null ? v.Y(yV) : v.h / 2;
    if (xU === null) svg.append(el("svg:line", { class: "handle", x1: 0, x2: v.w, y1: cy, y2: cy }));
    if (yV === null) svg.append(el("svg:line", { class: "handle", x1: cx, x2: cx, y1: 0, y2: v.h }));
    const handle = el("svg:circle", { id: "fixedpoint", class: "handle", cx, cy, r: 7 });
    handle.addEventListener("pointerdown", (ev) => dragFixedPoint(ev));
    svg.append(handle);
  }
  // rotate / shear (eq. 16): their centre as a ring to drag (`center:`; the default shown is
  // the loader's: the fixed points where the flows have them, else the image's centre)
  if ((typeof key.rotate === "number" && key.rotate) || (typeof key.shear === "number" && key.shear)) {
    const [W, H] = refSize();
    const given = Array.isArray(key.center) && key.center.length === 2 ? key.center : null;
    const c = given || [xU !== null ? xU : (W - 1) / 2, yV !== null ? yV : (H - 1) / 2];
    const ring = el("svg:circle", { id: "center", class: "handle center", cx: v.X(c[0]), cy: v.Y(c[1]), r: 9 });
    ring.append(el("svg:title", { text: `center of rotate/shear: [${c[0]}, ${c[1]}]${given ? "" : " (default)"}` }));
    ring.addEventListener("pointerdown", (ev) => dragCenter(ev));
    svg.append(ring);
  }
  if (S.arrows && S.info && S.info.flows[S.sel.layer]) drawArrows(svg, S.info.flows[S.sel.layer]);
  $("layername").textContent = layered() ? S.doc.layers[S.sel.layer].name || String(S.sel.layer) : "(the preset)";
}

function regionShape(region, v, other, li) {
  const g = el("svg:g", { class: other ? "other" : "" });
  const f = Number(region.feather) || 0;
  let shape = null;
  if (Array.isArray(region.ellipse)) {
    const [cx, cy, rx, ry] = region.ellipse;
    shape = el("svg:ellipse", { class: "region", cx: v.X(cx), cy: v.Y(cy), rx: rx * v.sx, ry: ry * v.sy });
    if (f) g.append(el("svg:ellipse", { class: "feather", cx: v.X(cx), cy: v.Y(cy), rx: (rx + f) * v.sx, ry: (ry + f) * v.sy }));
  } else if (Array.isArray(region.rect)) {
    const [x, y, w, h] = region.rect;
    shape = el("svg:rect", { class: "region", x: v.X(x - 0.5), y: v.Y(y + h - 0.5), width: w * v.sx, height: h * v.sy });
  } else if (Array.isArray(region.polygon)) {
    shape = el("svg:polygon", { class: "region", points: region.polygon.map(([x, y]) => `${v.X(x)},${v.Y(y)}`).join(" ") });
  }
  if (shape) {
    shape.id = `region-${li}`;
    if (!other) shape.addEventListener("pointerdown", (ev) => S.tool === "select" && dragRegion(ev, region));
    g.append(shape);
  }
  return g;
}

function drawArrows(svg, flow) {
  const v = view();
  const samples = [];
  for (let i = 1; i < 8; i++) for (let j = 1; j < 6; j++) samples.push([(i * v.w) / 8, (j * v.h) / 6]);
  const U = (X) => (flow.x ? flow.x.offset + flow.x.slope * X : 0);
  const V = (Y) => (flow.y ? flow.y.offset + flow.y.slope * (v.h - 1 - Y) : 0);
  const big = Math.max(1e-9, ...samples.map(([X, Y]) => Math.hypot(U(X), V(Y))));
  const gain = Math.min(1, v.w / 16 / big) * 1;
  for (const [X, Y] of samples) {
    const dx = U(X) * gain, dy = -V(Y) * gain;
    svg.append(el("svg:path", { class: "arrow", d: `M${X},${Y} l${dx},${dy}` }));
    svg.append(el("svg:circle", { class: "arrow", cx: X + dx, cy: Y + dy, r: 1.5 }));
  }
}

function svgPoint(ev) {
  const r = $("marks").getBoundingClientRect();
  const v = view();
  return [((ev.clientX - r.left) * v.w) / r.width, ((ev.clientY - r.top) * v.h) / r.height];
}

// The fixed point: x_U and y_V of the selected keyframe; a flow given by u0 and u1 too keeps
// its slope (the zoom rate) and follows with u0 = -u1 * x_U.
function dragFixedPoint(ev) {
  ev.preventDefault(); ev.stopPropagation();
  const { layer: li, key: ki } = S.sel;
  const key = keyframe(li, ki, true);
  beginGesture("drag");
  const move = (e) => {
    const v = view();
    const [X, Y] = svgPoint(e);
    if (key.x && typeof key.x.x_U === "number") {
      key.x.x_U = round(v.x(X), 1);
      if (typeof key.x.u0 === "number" && typeof key.x.u1 === "number") key.x.u0 = round(-key.x.u1 * key.x.x_U, 4);
    }
    if (key.y && typeof key.y.y_V === "number") {
      key.y.y_V = round(v.y(Y), 1);
      if (typeof key.y.v0 === "number" && typeof key.y.v2 === "number") key.y.v0 = round(-key.y.v2 * key.y.y_V, 4);
    }
    drawMarks(); refreshPanel(); edited();
  };
  followPointer(move, () => {
    endGesture("drag");
  });
}

function dragCenter(ev) {
  ev.preventDefault(); ev.stopPropagation();
  const key = keyframe(S.sel.layer, S.sel.key, true);
  beginGesture("drag");
  const move = (e) => {
    const v = view();
    const [X, Y] = svgPoint(e);
    key.center = [round(v.x(X), 1), round(v.y(Y), 1)];
    drawMarks(); refreshPanel(); edited();
  };
  followPointer(move, () => {
    endGesture("drag");
  });
}

function dragRegion(ev, region) {
  ev.preventDefault();
  const v = view();
  const [X0, Y0] = svgPoint(ev);
  const start = clone(region);
  beginGesture("drag");
  const move = (e) => {
    const [X, Y] = svgPoint(e);
    const dx = round((X - X0) / v.sx, 1), dy = round(-(Y - Y0) / v.sy, 1);
    if (start.ellipse) region.ellipse = [round(start.ellipse[0] + dx, 1), round(start.ellipse[1] + dy, 1), start.ellipse[2], start.ellipse[3]];
    if (start.rect) region.rect = [Math.round(start.rect[0] + dx), Math.round(start.rect[1] + dy), start.rect[2], start.rect[3]];
    if (start.polygon) region.polygon = start.polygon.map(([x, y]) => [round(x + dx, 1), round(y + dy, 1)]);
    drawMarks(); refreshPanel(); edited();
  };
  followPointer(move, () => {
    endGesture("drag");
  });
}

function setRegion(shape, values) {
  const path = [...layerPath(S.sel.layer), "region"];
  const old = getAt(S.doc, path);
  const region = { [shape]: values };
  if (old && old.feather !== undefined) region.feather = old.feather;
  setAt(S.doc, path, region);
  buildPanel(); drawMarks(); edited();
}

function drawShape(ev) {
  if (S.tool === "select") return;
  ev.preventDefault();
  const v = view();
  const [X0, Y0] = svgPoint(ev);
  if (S.tool === "polygon") {
    S.polygon = S.polygon || [];
    const p = [round(v.x(X0), 1), round(v.y(Y0), 1)];
    const first = S.polygon[0];
    if (first && S.polygon.length >= 3 && Math.hypot(v.X(first[0]) - X0, v.Y(first[1]) - Y0) < 8) {
      const points = S.polygon; S.polygon = null; setRegion("polygon", points);
    } else { S.polygon.push(p); drawMarks(); }
    return;
  }
  const ghost = el("svg:rect", { class: "region" });
  $("marks").append(ghost);
  let end = [X0, Y0];
  const move = (e) => {
    end = svgPoint(e);
    const [x, y] = [Math.min(X0, end[0]), Math.min(Y0, end[1])];
    ghost.setAttribute("x", x); ghost.setAttribute("y", y);
    ghost.setAttribute("width", Math.abs(end[0] - X0)); ghost.setAttribute("height", Math.abs(end[1] - Y0));
  };
  followPointer(move, () => {
    ghost.remove();
    const [x0, x1] = [v.x(Math.min(X0, end[0])), v.x(Math.max(X0, end[0]))];
    const [y0, y1] = [v.y(Math.max(Y0, end[1])), v.y(Math.min(Y0, end[1]))];  // y up
    if (x1 - x0 < 1 || y1 - y0 < 1) return;
    if (S.tool === "ellipse") setRegion("ellipse", [round((x0 + x1) / 2, 1), round((y0 + y1) / 2, 1), round((x1 - x0) / 2, 1), round((y1 - y0) / 2, 1)]);
    else setRegion("rect", [Math.round(x0), Math.round(y0), Math.max(1, Math.round(x1 - x0)), Math.max(1, Math.round(y1 - y0))]);
  });
}

// ---- the parameter panel, built from schema.json ---------------------------------------------
function resolve(node) {
  let guard = 0;
  while (node && node.$ref && guard++ < 10) node = S.schema.$defs[node.$ref.split("/").pop()];
  return node || {};
}
const types = (node) => (Array.isArray(node.type) ? node.type : node.type ? [node.type] : []);
function bounds(node) {
  const lo = node.minimum ?? node.exclusiveMinimum, hi = node.maximum ?? node.exclusiveMaximum;
  if (lo === undefined && hi === undefined) return "";
  const l = node.exclusiveMinimum !== undefined ? "(" : "[", r = node.exclusiveMaximum !== undefined ? ")" : "]";
  return `${l}${lo ?? "-inf"}, ${hi ?? "inf"}${r}`;
}

function field(container, key, node, path) {
  node = resolve(node);
  const t = types(node);
  const value = getAt(S.doc, path);
  const dp = pathText(path);
  const title = (node.description || "").slice(0, 400);
  if (t.includes("object") && node.properties) {
    const set = el("fieldset", { "data-path": dp, title });
    const on = el("input", { type: "checkbox" });
    on.checked = value !== undefined && value !== null;
    on.addEventListener("change", () => {
      setAt(S.doc, path, on.checked ? {} : undefined);
      buildPanel(); drawMarks(); edited();
    });
    set.append(el("legend", {}, on, ` ${key}`));
    if (on.checked) for (const [k, sub] of Object.entries(node.properties)) field(set, k, sub, [...path, k]);
    container.append(set);
    return;
  }
  const row = el("div", { class: "row", title });
  row.append(el("span", { class: "key", text: key }));
  let input;
  const commit = (v) => { setAt(S.doc, path, v); drawMarks(); edited(); };
  if (node.enum) {
    input = el("select", { "data-path": dp });
    input.append(el("option", { value: "", text: "(unset)" }));
    for (const option of node.enum) input.append(el("option", { value: String(option), text: String(option) }));
    input.value = value === undefined || value === null ? "" : String(value);
    input.addEventListener("change", () => commit(input.value === "" ? undefined : input.value));
  } else if (t.includes("number") || t.includes("integer")) {
    input = el("input", { type: "number", step: t.includes("integer") ? "1" : "any", "data-path": dp });
    const lo = node.minimum ?? node.exclusiveMinimum, hi = node.maximum ?? node.exclusiveMaximum;
    if (lo !== undefined) input.min = String(lo);
    if (hi !== undefined) input.max = String(hi);
    input.value = typeof value === "number" ? String(value) : "";
    input.addEventListener("input", () => {
      beginGesture("typing");  // until the field's change: one undo step
      if (input.value === "") commit(undefined);
      else if (Number.isFinite(Number(input.value))) commit(Number(input.value));
    });
    input.addEventListener("change", () => endGesture("typing"));
    row.append(input, el("span", { class: "hint", text: bounds(node) }));
    container.append(row);
    return;
  } else if (t.length === 1 && t[0] === "string") {
    input = el("input", { type: "text", "data-path": dp });
    input.value = value === undefined || value === null ? "" : String(value);
    input.addEventListener("change", () => commit(input.value === "" ? undefined : input.value));
  } else {  // anything else (arrays, unions, new kinds of field): its JSON, edited as text
    input = el("input", { type: "text", "data-path": dp, "data-json": "1" });
    input.value = value === undefined ? "" : JSON.stringify(value);
    input.addEventListener("change", () => {
      if (input.value.trim() === "") { commit(undefined); return; }
      try { commit(JSON.parse(input.value)); } catch (err) { showErrors(`field '${dp}': not JSON (${err.message})`); }
    });
  }
  row.append(input);
  container.append(row);
}

function section(title, props, base, skip = []) {
  const set = el("fieldset", {}, el("legend", { text: title }));
  for (const [k, node] of Object.entries(props || {})) if (!skip.includes(k)) field(set, k, node, [...base, k]);
  return set;
}

function buildPanel() {
  const panel = $("panel");
  panel.replaceChildren();
  const top = S.schema.properties;
  panel.append(section("preset", top, [], ["frames", "layers", "region"]));
  const li = S.sel.layer;
  if (layered()) {
    const layerSchema = resolve(S.schema.$defs.layer);
    const choose = el("select", { id: "layerselect" });
    S.doc.layers.forEach((layer, i) => choose.append(el("option", { value: String(i), text: layer.name || `layers[${i}]` })));
    choose.value = String(li);
    choose.addEventListener("change", () => select(Number(choose.value), 0));
    const set = section(`layer`, layerSchema.properties, ["layers", li], ["frames"]);
    set.querySelector("legend").append(" ", choose);
    panel.append(set);
  } else {
    panel.append(section("region", { region: top.region }, []));
  }
  const kf = resolve(S.schema.$defs.keyframe);
  panel.append(section(`keyframe ${S.sel.key}`, kf.properties, [...framesPath(li), S.sel.key]));
}

function refreshPanel() {
  document.querySelectorAll("#panel [data-path]").forEach((input) => {
    if (input === document.activeElement || input.tagName === "FIELDSET") return;
    const value = getAt(S.doc, input.dataset.path.match(/[^.[\]]+/g).map((p) => (/^\d+$/.test(p) ? Number(p) : p)));
    if (input.dataset.json) input.value = value === undefined ? "" : JSON.stringify(value);
    else input.value = value === undefined || value === null ? "" : String(value);
  });
}

// ---- save and render -------------------------------------------------------------------------
async function save(overwrite = false) {
  const body = { doc: S.doc, folder: $("savefolder").value, name: $("savename").value, overwrite };
  const response = await api("api/save", { json: body });
  const reply = await response.json();
  if (response.status === 409) {
    if (confirm(`${reply.exists} exists. Overwrite it?`)) return save(true);
    $("savemsg").textContent = "not saved";
  } else if (response.ok) {
    $("savemsg").textContent = `saved ${reply.saved}`;
  } else {
    $("savemsg").textContent = "";
    showErrors(reply.error);
  }
}

async function render(overwrite = false) {
  const response = await api("api/render", { json: { doc: S.doc, format: $("format").value, overwrite } });
  const reply = await response.json();
  if (response.status === 409) {
    if (confirm(`${reply.exists} exists. Overwrite it?`)) return render(true);
    return;
  }
  if (!response.ok) { $("rendermsg").textContent = reply.error; return; }
  $("rendermsg").textContent = `rendering ${reply.output}`;
  const poll = async () => {
    const job = await (await api("api/render")).json();
    $("progress").max = job.total || 1; $("progress").value = job.done;
    if (job.state === "running") { setTimeout(poll, 250); return; }
    $("rendermsg").textContent = job.state === "done"
      ? `wrote ${job.output} (${job.done} frames, ${job.seconds.toFixed(1)} s)` : `render failed: ${job.error}`;
  };
  poll();
}

// ---- start -----------------------------------------------------------------------------------
async function start() {
  const state = await (await api("api/state")).json();
  S.state = state; S.doc = state.doc; S.schema = state.schema;
  S.committed = JSON.stringify(S.doc);
  $("docname").textContent = state.name;
  $("docname").title = state.preset || "not saved yet";
  for (const m of state.methods) $("beside").append(el("option", { value: m, text: m }));
  for (const f of state.formats) $("format").append(el("option", { value: f, text: f }));
  for (const [name, folder] of Object.entries(state.folders)) {
    const base = folder.split("/").filter(Boolean).pop() || folder;
    const what = name === "out" ? "output folder" : "preset's folder";
    $("savefolder").append(el("option", { value: name, text: `in the ${what} (${base}/)`, title: folder }));
  }
  $("savename").value = state.name;
  $("base").src = `api/image?longest=${S.longest}&token=${encodeURIComponent(TOKEN)}`;
  await $("base").decode().catch(() => {});
  $("marks").addEventListener("pointerdown", drawShape);
  $("tool").addEventListener("change", () => { S.tool = $("tool").value; S.polygon = null; drawMarks(); });
  $("arrows").addEventListener("change", () => { S.arrows = $("arrows").checked; drawMarks(); });
  $("longest").addEventListener("change", async () => {
    S.longest = Number($("longest").value);
    $("base").src = `api/image?longest=${S.longest}&token=${encodeURIComponent(TOKEN)}`;
    await $("base").decode().catch(() => {});
    drawMarks(); edited();
  });
  $("beside").addEventListener("change", () => {
    S.beside = $("beside").value; $("besidefig").hidden = !S.beside; S.besideDirty = true; pumpBeside();
  });
  $("scrub").addEventListener("input", () => setFrame(Number($("scrub").value)));
  $("play").addEventListener("click", () => {
    S.playing = !S.playing; $("play").textContent = S.playing ? "pause" : "play";
    if (S.playing) schedulePlay();
  });
  $("addkey").addEventListener("click", addKeyframe);
  $("delkey").addEventListener("click", deleteKeyframe);
  $("save").addEventListener("click", () => save());
  $("undo").addEventListener("click", undo);
  $("redo").addEventListener("click", redo);
  document.addEventListener("keydown", undoKeys);
  undoButtons();
  $("render").addEventListener("click", () => render());
  buildPanel();
  drawMarks();
  edited();
  S.ready = true;
}
start();
