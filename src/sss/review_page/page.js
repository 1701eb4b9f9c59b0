// The review page of an SSS run (sss.review_page): timeline, frame with curves, corrections.
"use strict";
const META = JSON.parse(document.getElementById("meta").textContent);
const ARM_COLOURS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
  "#bcbd22", "#17becf"];
const CSS = getComputedStyle(document.documentElement);
const colour = (name) => CSS.getPropertyValue("--" + name).trim();
const STATUS = ["ok", "flagged", "dropped"];
const RANK = [0, 2, 1];  // a timeline pixel of several frames shows flagged before dropped before ok
const $ = (id) => document.getElementById(id);

// ---- the run's arrays (base64 little-endian, see sss.review_page.data)
function bytes(b64) {
  const s = atob(b64), out = new Uint8Array(s.length);
  for (let i = 0; i < s.length; i++) out[i] = s.charCodeAt(i);
  return out;
}
const N = META.n, ARMS = META.arms, K = META.curve_points;
const STATUS_CODES = bytes(META.status);
const REASON_INDEX = new Uint16Array(bytes(META.reason_index).buffer);
const FRAME_LIST = META.frames.list ? new Int32Array(bytes(META.frames.list).buffer) : null;
const IMAGES = META.images;
const STRIDE = 2 + 2 * ARMS + 2 * ARMS * K;
const ONE_ANIMAL = META.animal !== null && META.animal !== undefined;

const frameOf = (r) => (FRAME_LIST ? FRAME_LIST[r] : META.frames.start + r);
function lowerBound(sorted, value, length) {  // first index whose entry is >= value
  let lo = 0, hi = length;
  while (lo < hi) { const mid = (lo + hi) >> 1; if (sorted(mid) < value) lo = mid + 1; else hi = mid; }
  return lo;
}
const rowOf = (f) => Math.min(N - 1, lowerBound(frameOf, f, N));  // the row of frame f, or the next one
const statusOf = (r, a) => STATUS_CODES[r * ARMS + a];
const reasonsOf = (r, a) => META.reasons[REASON_INDEX[r * ARMS + a]];

// ---- curves: one <script> per chunk, loaded when a frame of it is shown (fetch() is blocked on file://)
const chunks = new Map(), loading = new Set(), failed = new Set();
window.SSS = {
  chunk(number, b64) {
    chunks.set(number, new Int16Array(bytes(b64).buffer));
    loading.delete(number);
    draw();
  },
};
function needChunk(c) {
  if (c < 0 || c * META.chunk >= N || chunks.has(c) || loading.has(c) || failed.has(c)) return;
  loading.add(c);
  const tag = document.createElement("script");
  tag.src = "curves/c" + String(c).padStart(5, "0") + ".js";
  tag.onerror = () => { loading.delete(c); failed.add(c); say("curves/" + tag.src.split("/").pop() + " is missing", true); };
  document.head.appendChild(tag);
}
function geometry(r) {  // {basal, tips[], curves[]} of row r in px, or null while its chunk loads
  const c = Math.floor(r / META.chunk);
  needChunk(c);
  const data = chunks.get(c);
  if (!data) return null;
  const at = (r - c * META.chunk) * STRIDE;
  const value = (i) => (data[at + i] === META.missing ? NaN : data[at + i] / META.quarter);
  const point = (i) => [value(i), value(i + 1)];
  const tips = [], curves = [];
  for (let a = 0; a < ARMS; a++) {
    tips.push(point(2 + 2 * a));
    const curve = [];
    for (let k = 0; k < K; k++) curve.push(point(2 + 2 * ARMS + 2 * (a * K + k)));
    curves.push(curve);
  }
  return { basal: point(0), tips, curves };
}
const finite = (p) => p && Number.isFinite(p[0]) && Number.isFinite(p[1]);

// ---- frame images: the nearest of the written ones (frames/<frame>.jpg), a few kept in memory
const imageCache = new Map();
function nearestImage(f) {
  if (!IMAGES.length) return null;
  const i = lowerBound((k) => IMAGES[k], f, IMAGES.length);
  const candidates = [IMAGES[Math.max(0, i - 1)], IMAGES[Math.min(IMAGES.length - 1, i)]];
  return candidates.reduce((best, k) => (Math.abs(k - f) < Math.abs(best - f) ? k : best));
}
function image(f, live) {  // live: decoded from the video by sss review --serve
  const key = (live ? "live/" : "") + f;
  if (imageCache.has(key)) return imageCache.get(key);
  const img = new Image();
  img.onload = draw;
  img.onerror = () => { img.failed = true; draw(); };
  img.src = (live ? "frame/" : "frames/") + f + ".jpg";
  imageCache.set(key, img);
  if (imageCache.size > 80) imageCache.delete(imageCache.keys().next().value);
  return img;
}
function shownImage(f) {  // [the frame whose image is shown, its image]: its own when served, else the nearest
  if (META.serve && !image(f, true).failed) return [f, image(f, true)];
  const k = nearestImage(f);
  return k === null ? [null, null] : [k, image(k, false)];
}

// ---- state
const view = { row: 0, zoom: false, editing: null, dragging: -1, stretch: -1 };
const selection = { start: frameOf(0), stop: frameOf(0) };
const fixes = { flips: [], drops: [], restarts: [], other: [] };

function mine(entry) { return ONE_ANIMAL ? entry.animal === META.animal : entry.animal === undefined; }
for (const entry of META.applied) {
  if (!mine(entry)) fixes.other.push(entry);
  else if (entry.flip) fixes.flips = xorRanges(fixes.flips, entry.flip[0], entry.flip[1]);
  else if (entry.drop) fixes.drops = unionRanges(fixes.drops, entry.drop[0], entry.drop[1]);
  else if (entry.restart) fixes.restarts.push(entry.restart);
}
const appliedFlips = fixes.flips.slice();

// ---- the corrections as ranges: flips toggle (a frame flipped twice is not flipped), drops add up
function xorRanges(ranges, a, b) {
  const ends = ranges.flatMap(([x, y]) => [x, y + 1]).concat([a, b + 1]).sort((p, q) => p - q), out = [];
  for (let i = 0; i + 1 < ends.length; i += 2) {
    if (ends[i] === ends[i + 1]) continue;
    if (out.length && out[out.length - 1][1] + 1 === ends[i]) out[out.length - 1][1] = ends[i + 1] - 1;
    else out.push([ends[i], ends[i + 1] - 1]);
  }
  return out;
}
function unionRanges(ranges, a, b) {
  const all = ranges.concat([[a, b]]).sort((p, q) => p[0] - q[0]), out = [];
  for (const [x, y] of all) {
    if (out.length && x <= out[out.length - 1][1] + 1) out[out.length - 1][1] = Math.max(out[out.length - 1][1], y);
    else out.push([x, y]);
  }
  return out;
}
const inRanges = (ranges, f) => ranges.some(([a, b]) => a <= f && f <= b);

// ---- the corrections file, as sss.track.corrections.format_entry writes its lines
const pt = (p) => "[" + p[0].toFixed(1) + ", " + p[1].toFixed(1) + "]";
function line(entry) {
  const kind = Object.keys(entry).find((k) => k !== "animal"), value = entry[kind];
  if (entry.animal !== undefined) return "{" + kind + ": [" + value[0] + ", " + value[1] + "], animal: " + entry.animal + "}";
  if (kind !== "restart") return kind + ": [" + value[0] + ", " + value[1] + "]";
  return "restart: {frame: " + value.frame + ", basal: " + pt(value.basal) + ", tips: [" + value.tips.map(pt).join(", ") + "]}";
}
function entries() {
  const own = fixes.flips.map((r) => ({ flip: r }))
    .concat(fixes.restarts.slice().sort((p, q) => p.frame - q.frame).map((r) => ({ restart: r })))
    .concat(fixes.drops.map((r) => ({ drop: r })));
  return (ONE_ANIMAL ? own.map((e) => ({ ...e, animal: META.animal })) : own).concat(fixes.other);
}
function yaml() {
  const list = entries();
  return "# Corrections for " + META.outdir + ", written by its review page (sss review)\n" +
    "# then: sss skeletonize VIDEO -o OUT --corrections this-file\n" +
    (list.length ? list.map((e) => "- " + line(e)).join("\n") + "\n" : "[]\n");
}

// ---- drawing the frame
const canvas = $("frame"), ctx = canvas.getContext("2d");
function sizeCanvas() {
  const width = canvas.clientWidth || 800, ratio = window.devicePixelRatio || 1;
  const height = Math.min(width * META.height / META.width, Math.max(240, window.innerHeight - 370));
  canvas.style.height = height + "px";
  canvas.width = Math.round(width * ratio);
  canvas.height = Math.round(height * ratio);
}
function viewBox(g) {  // [x0, y0, scale]: the frame (or, zoomed, the body) fitted into the canvas
  let box = [0, 0, META.width, META.height];
  if (view.zoom && g) {
    const xy = [g.basal, ...g.tips, ...g.curves.flat()].filter(finite);
    if (xy.length) {
      const xs = xy.map((p) => p[0]), ys = xy.map((p) => p[1]);
      const x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
      const margin = 0.2 * Math.max(x1 - x0, y1 - y0) + 15;
      box = [x0 - margin, y0 - margin, x1 - x0 + 2 * margin, y1 - y0 + 2 * margin];
    }
  }
  const scale = Math.min(canvas.width / box[2], canvas.height / box[3]);
  return [box[0] + box[2] / 2 - canvas.width / scale / 2, box[1] + box[3] / 2 - canvas.height / scale / 2, scale];
}
function dot(p, fill, radius, box) {
  if (!finite(p)) return;
  const [x0, y0, s] = box, ratio = window.devicePixelRatio || 1;
  ctx.beginPath();
  ctx.arc((p[0] - x0) * s, (p[1] - y0) * s, radius * ratio, 0, 2 * Math.PI);
  ctx.fillStyle = fill;
  ctx.fill();
  ctx.lineWidth = 1.5 * ratio;
  ctx.strokeStyle = "#fff";
  ctx.stroke();
}
function drawCurves(g, r, box) {
  const [x0, y0, s] = box, ratio = window.devicePixelRatio || 1, f = frameOf(r);
  const flipped = inRanges(fixes.flips, f) !== inRanges(appliedFlips, f);  // a flip made on this page
  const dropped = inRanges(fixes.drops, f);
  ctx.globalAlpha = dropped ? 0.35 : 1;
  g.curves.forEach((curve, a) => {
    ctx.beginPath();
    let open = false;
    for (const p of curve) {
      if (!finite(p)) { open = false; continue; }
      const x = (p[0] - x0) * s, y = (p[1] - y0) * s;
      if (open) ctx.lineTo(x, y); else ctx.moveTo(x, y);
      open = true;
    }
    ctx.setLineDash(statusOf(r, a) === 0 ? [] : [6 * ratio, 4 * ratio]);
    ctx.lineWidth = 2.5 * ratio;
    ctx.strokeStyle = ARM_COLOURS[a % ARM_COLOURS.length];
    ctx.stroke();
  });
  ctx.setLineDash([]);
  const basal = flipped ? g.tips[0] : g.basal, tips = flipped ? [g.basal] : g.tips;
  tips.forEach((t, a) => dot(t, ARM_COLOURS[a % ARM_COLOURS.length], 5, box));
  dot(basal, "#e00", 6, box);
  ctx.globalAlpha = 1;
}
function drawHandles(box) {
  if (!view.editing) return;
  const [x0, y0, s] = box, ratio = window.devicePixelRatio || 1;
  view.editing.points.forEach((p, i) => {
    const x = (p[0] - x0) * s, y = (p[1] - y0) * s;
    ctx.beginPath();
    ctx.arc(x, y, 9 * ratio, 0, 2 * Math.PI);
    ctx.lineWidth = 3 * ratio;
    ctx.strokeStyle = i === 0 ? "#e00" : ARM_COLOURS[(i - 1) % ARM_COLOURS.length];
    ctx.stroke();
    ctx.fillStyle = "#fff";
    ctx.font = "bold " + 11 * ratio + "px system-ui, sans-serif";
    ctx.fillText(i === 0 ? "basal" : "tip " + i, x + 12 * ratio, y - 8 * ratio);
  });
}
function draw() {
  const r = view.row, f = frameOf(r), g = geometry(r), box = viewBox(g);
  const [x0, y0, s] = box;
  ctx.fillStyle = "#777";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  const [shown, img] = shownImage(f);
  if (img && img.complete && img.naturalWidth) {
    ctx.drawImage(img, -x0 * s, -y0 * s, META.width * s, META.height * s);
  }
  if (g) drawCurves(g, r, box);
  drawHandles(box);
  $("image-note").textContent = shown === null ? "no frame images (the video was not found)" :
    shown !== f ? "image of frame " + shown + " (the nearest written)" : "";
  if (g && (!img || img.failed || (img.complete && img.naturalWidth))) {  // drawn whole: curves and image (the tests wait on it)
    window.sssShown = f;
    if (!window.sssFirstDrawn) window.sssFirstDrawn = performance.now();
  }
  drawTimelines();
}

// ---- timelines: the whole run, and 200 frames around the current one
const overview = $("overview"), detail = $("detail");
const BAND = { stretch: [2, 8], fixes: [12, 8], arms: 24 };
function timelineRange(c) {
  if (c === overview) return [0, N];
  const half = 100, a = Math.max(0, Math.min(view.row - half, N - 2 * half));
  return [a, Math.min(N, a + 2 * half)];
}
function sizeTimelines() {
  const ratio = window.devicePixelRatio || 1, rowHeight = Math.max(4, Math.min(12, 36 / ARMS));
  for (const c of [overview, detail]) {
    c.style.height = BAND.arms + ARMS * rowHeight + 6 + "px";
    c.width = Math.round((c.clientWidth || 800) * ratio);
    c.height = Math.round((BAND.arms + ARMS * rowHeight + 6) * ratio);
    c.rowHeight = rowHeight;
  }
  overview.bins = null;
}
function statusBins(c, a0, a1) {  // the highest-ranked status per pixel column and arm
  const bins = new Uint8Array(c.width * ARMS), per = (a1 - a0) / c.width;
  for (let x = 0; x < c.width; x++) {
    const r0 = a0 + Math.floor(x * per), r1 = Math.max(r0 + 1, a0 + Math.floor((x + 1) * per));
    for (let a = 0; a < ARMS; a++) {
      let best = 0;
      for (let r = r0; r < Math.min(r1, a1); r++) if (RANK[statusOf(r, a)] > RANK[best]) best = statusOf(r, a);
      bins[x * ARMS + a] = best;
    }
  }
  return bins;
}
function drawTimeline(c) {
  const t = c.getContext("2d"), ratio = window.devicePixelRatio || 1, [a0, a1] = timelineRange(c);
  const xOf = (row) => ((row - a0) / (a1 - a0)) * c.width;
  const xOfFrame = (f) => xOf(rowOf(f));
  t.clearRect(0, 0, c.width, c.height);
  if (c === overview && !c.bins) c.bins = statusBins(c, 0, N);
  const bins = c === overview ? c.bins : statusBins(c, a0, a1), hues = STATUS.map(colour);
  for (let a = 0; a < ARMS; a++) {
    const y = (BAND.arms + a * c.rowHeight) * ratio, h = (c.rowHeight - 1) * ratio;
    for (let x = 0; x < c.width; x++) { t.fillStyle = hues[bins[x * ARMS + a]]; t.fillRect(x, y, 1, h); }
  }
  const band = (rows, y, h, fill, minWidth) => {
    t.fillStyle = fill;
    t.fillRect(rows[0], y * ratio, Math.max(minWidth * ratio, rows[1] - rows[0]), h * ratio);
  };
  const span = (a, b) => [xOfFrame(a), xOf(rowOf(b) + 1)];
  META.stretches.forEach((s, k) => band([xOf(s.first), xOf(s.last + 1)], BAND.stretch[0], BAND.stretch[1],
    k === view.stretch ? "#e65100" : colour("stretch"), 2));
  fixes.flips.forEach(([a, b]) => band(span(a, b), BAND.fixes[0], BAND.fixes[1] / 2, colour("flip"), 2));
  fixes.drops.forEach(([a, b]) => band(span(a, b), BAND.fixes[0] + BAND.fixes[1] / 2, BAND.fixes[1] / 2, colour("drop"), 2));
  fixes.restarts.forEach((r) => band([xOfFrame(r.frame), xOfFrame(r.frame)], 0, c.height / ratio, colour("restart"), 3));
  t.fillStyle = "rgba(30, 136, 229, 0.18)";
  const sel = span(selection.start, selection.stop);
  t.fillRect(sel[0], 0, Math.max(2, sel[1] - sel[0]), c.height);
  t.fillStyle = "#000";
  t.fillRect(Math.min(c.width - 2 * ratio, xOf(view.row)), 0, 2 * ratio, c.height);
}
function drawTimelines() { drawTimeline(overview); drawTimeline(detail); }
for (const c of [overview, detail]) {
  c.addEventListener("click", (event) => {
    const [a0, a1] = timelineRange(c), rect = c.getBoundingClientRect();
    const row = Math.min(N - 1, Math.max(0, Math.floor(a0 + ((event.clientX - rect.left) / rect.width) * (a1 - a0))));
    const k = META.stretches.findIndex((s) => s.first <= row && row <= s.last);
    if (event.shiftKey) setSelection(frameOf(view.row), frameOf(row));  // select from here to there
    else if (k >= 0 && event.clientY - rect.top < (BAND.stretch[0] + BAND.stretch[1] + 2)) chooseStretch(k, false);
    go(row);
  });
}

// ---- moving around
function go(row) {
  view.row = Math.min(N - 1, Math.max(0, row));
  const f = frameOf(view.row);
  $("frame-no").textContent = f;
  $("goto").value = f;
  const states = [];
  for (let a = 0; a < ARMS; a++) {
    const why = reasonsOf(view.row, a) || STATUS[statusOf(view.row, a)];
    states.push((ARMS > 1 ? "arm " + (a + 1) + ": " : "") + why);
  }
  const worst = Math.max(...Array.from({ length: ARMS }, (_, a) => RANK[statusOf(view.row, a)]));
  const pending = [inRanges(fixes.flips, f) !== inRanges(appliedFlips, f) ? "flipped" : "",
    inRanges(fixes.drops, f) ? "dropped" : "", fixes.restarts.some((x) => x.frame === f) ? "restarted here" : ""];
  $("frame-status").textContent = states.join("; ");
  $("frame-fixes").textContent = pending.filter(Boolean).map((w) => "corrections: " + w).join(", ");
  $("frame-status").className = STATUS[RANK.indexOf(worst)];
  if (view.editing) $("restart-frame").textContent = f;
  needChunk(Math.floor((view.row + META.chunk / 2) / META.chunk));
  draw();
}
function chooseStretch(k, jump = true) {
  const s = META.stretches[k];
  view.stretch = k;
  setSelection(s.start, s.stop);
  document.querySelectorAll("#stretches li").forEach((li, i) => li.classList.toggle("current", i === k));
  const li = document.querySelectorAll("#stretches li")[k];
  if (li) li.scrollIntoView({ block: "nearest" });
  if (jump) go(s.first);
}
function setSelection(a, b) {
  selection.start = Math.min(a, b);
  selection.stop = Math.max(a, b);
  $("sel-start").value = selection.start;
  $("sel-stop").value = selection.stop;
  drawTimelines();
}
function nextStretch(step) {
  const f = frameOf(view.row), list = META.stretches;
  const order = step > 0 ? list.map((_, k) => k) : list.map((_, k) => list.length - 1 - k);
  const k = order.find((i) => (step > 0 ? list[i].start > f : list[i].start < f));
  if (k !== undefined) chooseStretch(k);
}

// ---- making corrections
function say(text, error = false) { $("message").textContent = text; $("message").className = error ? "error" : ""; }
function changed(text) { say(text); showCorrections(); go(view.row); }
function flip() {
  if (ARMS !== 1) return say("flip swaps head and tail of a one-arm body; this run has " + ARMS + " arms", true);
  fixes.flips = xorRanges(fixes.flips, selection.start, selection.stop);
  changed("flip: frames " + selection.start + "-" + selection.stop);
}
function drop() {
  fixes.drops = unionRanges(fixes.drops, selection.start, selection.stop);
  changed("drop: frames " + selection.start + "-" + selection.stop);
}
function startPoints() {
  if (ONE_ANIMAL) return say("this is one animal of " + META.animals_in_video + ": a restart is not possible here " +
    "(run that animal alone with --include around it)", true);
  // the stretch's own restart points inside it (the tracker's are what went wrong there), else the tracker's
  const g = geometry(view.row), s = META.stretches[view.stretch];
  const fix = s && s.fixes.find((e) => e.restart), inside = s && s.first <= view.row && view.row <= s.last;
  let basal = g && g.basal, tips = g && g.tips;
  if (fix && (inside || !(finite(basal) && tips.every(finite)))) ({ basal, tips } = fix.restart);
  if (!(finite(basal) && tips && tips.every(finite))) {
    basal = [META.width * 0.4, META.height / 2];
    tips = Array.from({ length: ARMS }, (_, a) => [META.width * 0.6, META.height * (a + 1) / (ARMS + 1)]);
  }
  view.editing = { points: [basal.slice(), ...tips.map((t) => t.slice())] };
  canvas.classList.add("editing");
  $("restart-bar").hidden = false;
  $("restart-frame").textContent = frameOf(view.row);
  say("drag the basal point and each tip onto the body, then add the restart");
  draw();
}
function addRestart() {
  if (!view.editing) return;
  const [basal, ...tips] = view.editing.points.map((p) => [Math.round(p[0] * 10) / 10, Math.round(p[1] * 10) / 10]);
  const frame = frameOf(view.row);
  fixes.restarts = fixes.restarts.filter((r) => r.frame !== frame).concat([{ frame, basal, tips }]);
  cancelPoints();
  changed("restart at frame " + frame);
}
function cancelPoints() {
  view.editing = null;
  view.dragging = -1;
  canvas.classList.remove("editing");
  $("restart-bar").hidden = true;
  draw();
}
function remove(kind, index) {
  fixes[kind].splice(index, 1);
  changed("removed");
}
function showCorrections() {
  const list = $("corrections");
  list.textContent = "";
  const applied = new Set(META.applied.map(line));
  const add = (text, kind, index) => {
    const li = document.createElement("li"), label = document.createElement("span");
    label.textContent = text;
    li.appendChild(label);
    if (applied.has(text)) { li.classList.add("applied"); label.textContent += "  (applied in this run)"; }
    if (kind) {
      const button = document.createElement("button");
      button.textContent = "\u00d7";
      button.title = "remove";
      button.onclick = () => remove(kind, index);
      li.appendChild(button);
    }
    list.appendChild(li);
  };
  const tag = (e) => line(ONE_ANIMAL ? { ...e, animal: META.animal } : e);
  fixes.flips.forEach((r, i) => add(tag({ flip: r }), "flips", i));
  fixes.restarts.forEach((r, i) => add(tag({ restart: r }), "restarts", i));
  fixes.drops.forEach((r, i) => add(tag({ drop: r }), "drops", i));
  fixes.other.forEach((e) => add(line(e), null));
  if (!list.children.length) {
    const li = document.createElement("li");
    li.className = "empty";
    li.textContent = "none yet: choose a stretch, then flip, drop or restart";
    list.appendChild(li);
  }
  $("yaml").textContent = yaml();
}
function download() {
  const url = URL.createObjectURL(new Blob([yaml()], { type: "text/yaml" }));
  const a = document.createElement("a");
  a.href = url;
  a.download = "corrections.yaml";
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}
async function save() {
  const answer = await fetch("corrections", { method: "POST", body: yaml() });
  say(answer.ok ? await answer.text() : "not saved: " + (await answer.text()), !answer.ok);
}

// ---- dragging the restart points
function framePoint(event) {
  const rect = canvas.getBoundingClientRect(), [x0, y0, s] = viewBox(geometry(view.row));
  const ratio = canvas.width / rect.width;
  return [x0 + ((event.clientX - rect.left) * ratio) / s, y0 + ((event.clientY - rect.top) * ratio) / s];
}
function handleClient(i) {  // where handle i is on the screen (for the tests)
  const rect = canvas.getBoundingClientRect(), [x0, y0, s] = viewBox(geometry(view.row));
  const p = view.editing.points[i], ratio = rect.width / canvas.width;
  return { x: rect.left + (p[0] - x0) * s * ratio, y: rect.top + (p[1] - y0) * s * ratio };
}
canvas.addEventListener("mousedown", (event) => {
  if (!view.editing) return;
  const [x0, y0, s] = viewBox(geometry(view.row)), p = framePoint(event);
  const reach = (14 * (window.devicePixelRatio || 1)) / s;
  const d = view.editing.points.map((q) => Math.hypot(q[0] - p[0], q[1] - p[1]));
  const i = d.indexOf(Math.min(...d));
  view.dragging = d[i] <= reach ? i : -1;
  void x0; void y0;
});
window.addEventListener("mousemove", (event) => {
  if (!view.editing || view.dragging < 0) return;
  const [x, y] = framePoint(event);
  view.editing.points[view.dragging] = [Math.min(META.width - 1, Math.max(0, x)), Math.min(META.height - 1, Math.max(0, y))];
  draw();
});
window.addEventListener("mouseup", () => { view.dragging = -1; });

// ---- keys and buttons
document.addEventListener("keydown", (event) => {
  if (event.target.tagName === "INPUT" && event.key !== "Escape" && event.key !== "Enter") return;
  const step = { ArrowLeft: -1, ArrowRight: 1, PageUp: -100, PageDown: 100 }[event.key];
  const actions = {
    Home: () => go(0), End: () => go(N - 1), n: () => nextStretch(1), p: () => nextStretch(-1),
    "[": () => setSelection(frameOf(view.row), Math.max(frameOf(view.row), selection.stop)),
    "]": () => setSelection(Math.min(frameOf(view.row), selection.start), frameOf(view.row)),
    f: flip, d: drop, r: () => (view.editing ? addRestart() : startPoints()),
    Enter: () => (event.target.id === "goto" ? go(rowOf(+event.target.value)) : addRestart()),
    Escape: cancelPoints, z: () => { view.zoom = !view.zoom; draw(); },
  };
  if (step !== undefined) go(view.row + step * (event.shiftKey && Math.abs(step) === 1 ? 10 : 1));
  else if (actions[event.key] && !event.ctrlKey && !event.metaKey && !event.altKey) actions[event.key]();
  else return;
  event.preventDefault();
});
$("goto").addEventListener("change", (e) => go(rowOf(+e.target.value)));
for (const id of ["sel-start", "sel-stop"]) {
  $(id).addEventListener("change", () => setSelection(+$("sel-start").value, +$("sel-stop").value));
}
$("btn-flip").onclick = flip;
$("btn-drop").onclick = drop;
$("btn-points").onclick = startPoints;
$("btn-restart").onclick = addRestart;
$("btn-cancel").onclick = cancelPoints;
$("btn-download").onclick = download;
$("btn-save").onclick = save;
$("btn-flip").disabled = ARMS !== 1;
$("btn-points").disabled = ONE_ANIMAL;
$("btn-save").hidden = !META.serve;

// ---- the page
function showStretches() {
  const list = $("stretches");
  META.stretches.forEach((s, k) => {
    const li = document.createElement("li");
    li.innerHTML = "<span class='kind'></span> <span class='span'></span>: <span class='why'></span><span class='fix'></span>";
    li.querySelector(".kind").textContent = "#" + (k + 1) + " " + s.kind;
    li.querySelector(".span").textContent = "frames " + s.start + "-" + s.stop + " (" + (s.stop - s.start + 1) + ")";
    li.querySelector(".why").textContent = s.reasons.join(", ");
    li.querySelector(".fix").textContent = s.fixes.length ? "fix: " + line(s.fixes[0]) : "";
    li.onclick = () => chooseStretch(k);
    list.appendChild(li);
  });
  $("stretch-count").textContent = "(" + META.stretches.length + ")";
}
function start() {
  let flagged = 0;
  for (let r = 0; r < N; r++) for (let a = 0; a < ARMS; a++) if (statusOf(r, a) === 1) { flagged++; break; }
  $("title").textContent = "Review of " + META.outdir + (ONE_ANIMAL ? " (animal " + META.animal + ")" : "");
  $("summary").textContent = N + " frames, " + ARMS + " arm(s); " + flagged + " frame(s) with a flagged arm; " +
    META.stretches.length + " stretch(es) to look at; " + IMAGES.length + " frame images" +
    (META.video ? " from " + META.video : "") + ".";
  $("command").textContent = "sss skeletonize " + (META.video || "VIDEO") + " -o OUT --corrections corrections.yaml";
  document.title = "SSS review: " + META.outdir;
  showStretches();
  showCorrections();
  sizeCanvas();
  sizeTimelines();
  if (META.stretches.length) chooseStretch(0); else go(0);
}
window.addEventListener("resize", () => { sizeCanvas(); sizeTimelines(); draw(); });
window.sssPage = { handleClient, yaml, entries, go, frame: () => frameOf(view.row), fixes };
start();
