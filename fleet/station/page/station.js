// The fleet station's page: a chart of the fleet (north up, metres of the scenario's local
// frame, no tiles) and the thesis GUI's controls per Rescuerunner, over one WebSocket.
// Everything it shows comes from the server's "hello" and "state" messages (docs/station.md).
"use strict";

const TRACK_POINTS = 600;   // recent positions kept per vessel
const canvas = document.getElementById("chart");
const ctx = canvas.getContext("2d");
const boatsDiv = document.getElementById("boats");
let hello = null;           // the server's description of the run
let state = null;           // the last state message
const meta = new Map();     // vessel id -> its entry in the hello
let byId = new Map();       // vessel id -> its entry in the last state
const tracks = new Map();   // vessel id -> [[x, y], ...]
const contacts = [];        // [x, y] of contacts seen
let view = { cx: 0, cy: 0, scale: 1, fitted: false };  // centre (north, east) and px per m
let selected = null;        // the vessel the keyboard drives
const sticks = new Map();   // vessel id -> {throttle_pct, handlebar_deg}
const socket = new WebSocket(`ws://${location.host}/ws`);

function send(obj) {
  if (socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(obj));
}

socket.onopen = () => { document.getElementById("banner").textContent = "connected"; };
socket.onclose = () => {
  document.getElementById("gone").style.display = "block";
  document.getElementById("banner").textContent = "disconnected";
};
socket.onmessage = (ev) => {
  const msg = JSON.parse(ev.data);
  if (msg.type === "hello") onHello(msg);
  else if (msg.type === "state") onState(msg);
};

// -- messages -------------------------------------------------------------------------------
function onHello(msg) {
  hello = msg;
  meta.clear();
  for (const v of msg.vessels) meta.set(v.id, v);
  document.body.dataset.vessels = msg.vessels.length;
  boatsDiv.innerHTML = "";
  for (const v of msg.vessels) if (v.controls) boatsDiv.appendChild(panel(v));
  if (msg.mode === "replay") {
    boatsDiv.innerHTML = `<p>Replay of a finished run (${msg.duration_s.toFixed(1)} s): the slider
      jumps, play runs it at the speed chosen. No controls.</p>`;
    document.getElementById("replay").style.display = "block";
    document.getElementById("slider").max = Math.round(msg.duration_s * 10);
  }
}

function onState(msg) {
  if (msg.reset) { tracks.clear(); contacts.length = 0; }
  state = msg;
  byId = new Map(msg.vessels.map(v => [v.id, v]));
  for (const v of msg.vessels) {
    let tr = tracks.get(v.id);
    if (!tr) { tr = []; tracks.set(v.id, tr); }
    if (v.trail) tr.push(...v.trail);
    tr.push([v.x, v.y]);
    if (tr.length > TRACK_POINTS) tr.splice(0, tr.length - TRACK_POINTS);
  }
  for (const c of msg.contacts || []) contacts.push(c);
  document.body.dataset.t = msg.t;
  document.getElementById("banner").textContent =
    `${hello ? hello.scenario : ""}  t = ${msg.t.toFixed(1)} s  ${msg.vessels.length} vessels` +
    (msg.ships && msg.ships.length ? `, ${msg.ships.length} ships` : "") +
    (msg.dropped ? `  (${msg.dropped} frames dropped for this page)` : "");
  if (hello && hello.mode === "replay") {
    document.getElementById("slider").value = Math.round(msg.t * 10);
    document.getElementById("clock").textContent = `${msg.t.toFixed(1)} s`;
  }
  if (!view.fitted) fit();
  for (const p of msg.panels || []) updatePanel(p);
  draw();
}

// -- the chart ------------------------------------------------------------------------------
function fit() {
  const xs = state.vessels.map(v => v.x), ys = state.vessels.map(v => v.y);
  if (!xs.length) return;
  const minx = Math.min(...xs), maxx = Math.max(...xs), miny = Math.min(...ys), maxy = Math.max(...ys);
  view.cx = (minx + maxx) / 2; view.cy = (miny + maxy) / 2;
  const span = Math.max(maxx - minx, maxy - miny, 100) * 1.6;
  view.scale = Math.min(canvas.width, canvas.height) / span;
  view.fitted = true;
}

function toScreen(north, east) {
  return [canvas.width / 2 + (east - view.cy) * view.scale,
          canvas.height / 2 - (north - view.cx) * view.scale];
}

function niceStep(metres) {
  const p = Math.pow(10, Math.floor(Math.log10(metres)));
  for (const k of [1, 2, 5, 10]) if (k * p >= metres) return k * p;
  return 10 * p;
}

function lossColour(loss) {
  const a = Math.max(0, Math.min(1, loss));
  return `rgb(${Math.round(60 + 195 * a)},${Math.round(220 - 180 * a)},60)`;
}

function draw() {
  canvas.width = canvas.clientWidth; canvas.height = canvas.clientHeight;
  ctx.fillStyle = "#0e3550"; ctx.fillRect(0, 0, canvas.width, canvas.height);
  if (!state) return;
  drawGrid();
  if (hello && hello.land) drawLand(hello.land);
  for (const ship of state.ships || []) drawShip(ship);
  for (const v of state.vessels) drawRoute(v);
  for (const v of state.vessels) drawTrack(v);
  for (const v of state.vessels) drawLink(v);
  for (const v of state.vessels) drawVessel(v);
  ctx.strokeStyle = "#f44"; ctx.lineWidth = 2;
  for (const [x, y] of contacts) {
    const [sx, sy] = toScreen(x, y);
    ctx.beginPath(); ctx.moveTo(sx - 6, sy - 6); ctx.lineTo(sx + 6, sy + 6);
    ctx.moveTo(sx + 6, sy - 6); ctx.lineTo(sx - 6, sy + 6); ctx.stroke();
  }
  drawScaleBar();
}

function drawGrid() {
  const step = niceStep(100 / view.scale);
  ctx.strokeStyle = "#1d4a6a"; ctx.lineWidth = 1; ctx.fillStyle = "#5a84a0";
  const halfN = canvas.height / 2 / view.scale, halfE = canvas.width / 2 / view.scale;
  for (let n = Math.floor((view.cx - halfN) / step) * step; n <= view.cx + halfN; n += step) {
    const [, sy] = toScreen(n, 0);
    ctx.beginPath(); ctx.moveTo(0, sy); ctx.lineTo(canvas.width, sy); ctx.stroke();
    ctx.fillText(`${n} N`, 2, sy - 2);
  }
  for (let e = Math.floor((view.cy - halfE) / step) * step; e <= view.cy + halfE; e += step) {
    const [sx] = toScreen(0, e);
    ctx.beginPath(); ctx.moveTo(sx, 0); ctx.lineTo(sx, canvas.height); ctx.stroke();
    ctx.fillText(`${e} E`, sx + 2, canvas.height - 2);
  }
  ctx.fillStyle = "#dde"; ctx.fillText("N", canvas.width - 16, 16);
}

function drawLand(polygons) {
  ctx.fillStyle = "#4b5a35"; ctx.strokeStyle = "#8a9a60";
  for (const ring of polygons) {
    ctx.beginPath();
    ring.forEach(([x, y], k) => { const [sx, sy] = toScreen(x, y); k ? ctx.lineTo(sx, sy) : ctx.moveTo(sx, sy); });
    ctx.closePath(); ctx.fill(); ctx.stroke();
  }
}

function drawRoute(v) {
  if (!v.wps || !v.wps.length) return;
  ctx.strokeStyle = "#7fb3d5"; ctx.setLineDash([4, 4]); ctx.lineWidth = 1;
  ctx.beginPath();
  const [x0, y0] = toScreen(v.x, v.y); ctx.moveTo(x0, y0);
  for (const [x, y] of v.wps) { const [sx, sy] = toScreen(x, y); ctx.lineTo(sx, sy); }
  ctx.stroke(); ctx.setLineDash([]);
  for (const [x, y] of v.wps) {
    const [sx, sy] = toScreen(x, y);
    ctx.beginPath(); ctx.arc(sx, sy, Math.max(v.ra * view.scale, 2), 0, 2 * Math.PI); ctx.stroke();
  }
  if (v.station) {
    const [sx, sy] = toScreen(v.station[0], v.station[1]);
    ctx.strokeStyle = "#fc3"; ctx.beginPath();
    ctx.moveTo(sx - 5, sy); ctx.lineTo(sx + 5, sy); ctx.moveTo(sx, sy - 5); ctx.lineTo(sx, sy + 5);
    ctx.stroke();
  }
}

function drawTrack(v) {
  const tr = tracks.get(v.id);
  if (!tr || tr.length < 2) return;
  ctx.strokeStyle = "#9cc8e0"; ctx.lineWidth = 1; ctx.beginPath();
  tr.forEach(([x, y], k) => { const [sx, sy] = toScreen(x, y); k ? ctx.lineTo(sx, sy) : ctx.moveTo(sx, sy); });
  ctx.stroke();
}

function drawLink(v) {
  if (!v.link) return;
  const to = byId.get(v.link.to);
  if (!to) return;
  const [ax, ay] = toScreen(v.x, v.y), [bx, by] = toScreen(to.x, to.y);
  ctx.strokeStyle = lossColour(v.link.loss); ctx.lineWidth = 2; ctx.setLineDash([2, 3]);
  ctx.beginPath(); ctx.moveTo(ax, ay); ctx.lineTo(bx, by); ctx.stroke(); ctx.setLineDash([]);
}

function hull(len, beam) {  // a pointed bow over the forward quarter, bow up
  ctx.beginPath(); ctx.moveTo(0, -len / 2); ctx.lineTo(beam / 2, -len / 4);
  ctx.lineTo(beam / 2, len / 2); ctx.lineTo(-beam / 2, len / 2); ctx.lineTo(-beam / 2, -len / 4);
  ctx.closePath();
}

function drawShip(s) {  // a traffic ship: grey, of its size, named when there is room
  const [sx, sy] = toScreen(s.x, s.y);
  const len = Math.max(s.length_m * view.scale, 8), beam = Math.max(s.beam_m * view.scale, 3);
  ctx.save(); ctx.translate(sx, sy); ctx.rotate(s.psi);
  ctx.fillStyle = "#9aa6b0"; hull(len, beam); ctx.fill(); ctx.restore();
  if (len > 30) { ctx.fillStyle = "#9aa6b0"; ctx.fillText(s.id, sx + beam / 2 + 3, sy + 10); }
}

function drawVessel(v) {
  const m = meta.get(v.id) || { length_m: 4, beam_m: 1.5 };
  const [sx, sy] = toScreen(v.x, v.y);
  const len = Math.max(m.length_m * view.scale, 12), beam = Math.max(m.beam_m * view.scale, 5);
  ctx.save(); ctx.translate(sx, sy); ctx.rotate(v.psi);  // psi from north, clockwise
  ctx.fillStyle = v.id === selected ? "#fc3" : (m.type === "egoboat" ? "#f80" : "#fff");
  hull(len, beam); ctx.fill(); ctx.restore();
  if (v.failsafe) {
    ctx.strokeStyle = "#f33"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(sx, sy, len, 0, 2 * Math.PI); ctx.stroke();
  }
  ctx.fillStyle = "#dde"; ctx.fillText(v.id, sx + len / 2 + 3, sy - 3);
}

function drawScaleBar() {
  const metres = niceStep(120 / view.scale), px = metres * view.scale;
  const x0 = 12, y0 = 56;  // under the banner, clear of the replay bar
  ctx.strokeStyle = "#fff"; ctx.lineWidth = 2;
  ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x0 + px, y0);
  ctx.moveTo(x0, y0 - 4); ctx.lineTo(x0, y0 + 4); ctx.moveTo(x0 + px, y0 - 4);
  ctx.lineTo(x0 + px, y0 + 4); ctx.stroke();
  ctx.fillStyle = "#fff"; ctx.fillText(`${metres} m`, x0 + px / 2 - 12, y0 - 6);
}

// pan and zoom
let drag = null;
canvas.addEventListener("mousedown", e => { drag = [e.clientX, e.clientY]; });
window.addEventListener("mouseup", () => { drag = null; });
window.addEventListener("mousemove", e => {
  if (!drag) return;
  view.cy -= (e.clientX - drag[0]) / view.scale; view.cx += (e.clientY - drag[1]) / view.scale;
  drag = [e.clientX, e.clientY]; draw();
});
canvas.addEventListener("wheel", e => {
  e.preventDefault(); view.scale *= e.deltaY < 0 ? 1.2 : 1 / 1.2; draw();
});

// -- the thesis GUI's panel, per Rescuerunner -----------------------------------------------
const BUTTONS = [["connect", "Connect"], ["start", "Start"], ["stop", "Stop"], ["init", "Init"],
                 ["relay_manual", "Relay manual"], ["relay_auto", "Relay automatic"]];
const MODES = [["manual", "Manual"], ["semi_manual", "Semi manual"], ["follow_me", "Follow me"]];

function panel(v) {
  const div = document.createElement("div");
  div.className = "boat"; div.id = `boat-${v.id}`;
  div.innerHTML = `<h3>${v.id} <small>(${v.type})</small></h3>
    <div class="row">${BUTTONS.map(([c, label]) =>
      `<button data-command="${c}">${label}</button>`).join("")}</div>
    <div class="row">${MODES.map(([m, label]) =>
      `<button data-mode="${m}">${label}</button>`).join("")}</div>
    <div class="row">throttle <input type="range" data-stick="throttle_pct" min="0" max="100" value="0">
      <span data-show="throttle_pct">0</span> %</div>
    <div class="row">handlebar <input type="range" data-stick="handlebar_deg" min="-30" max="30" value="0">
      <span data-show="handlebar_deg">0</span> deg</div>
    <div class="row">heading <input type="number" data-field="heading_deg" value="0"> deg
      speed <input type="number" data-field="speed_mps" value="3" step="0.5"> m/s</div>
    <div class="row">distance <input type="number" data-field="distance_m" value="${v.follow_distance_m ?? 25}"> m
      angle <input type="number" data-field="angle_deg" value="${v.follow_angle_deg ?? 180}"> deg</div>
    <div class="row" data-show="status">-</div>
    <div class="log" data-show="log"></div>`;
  div.addEventListener("click", () => select(v.id));
  for (const b of div.querySelectorAll("button[data-command]"))
    b.addEventListener("click", () => send({ type: "command", vessel: v.id, command: b.dataset.command }));
  for (const b of div.querySelectorAll("button[data-mode]"))
    b.addEventListener("click", () => send(modeMessage(v.id, b.dataset.mode, div)));
  sticks.set(v.id, { throttle_pct: 0, handlebar_deg: 0 });
  for (const s of div.querySelectorAll("input[data-stick]"))
    s.addEventListener("input", () => setStick(v.id, s.dataset.stick, Number(s.value)));
  return div;
}

function field(div, name) { return Number(div.querySelector(`[data-field=${name}]`).value); }

function modeMessage(id, mode, div) {
  const msg = { type: "mode", vessel: id, mode };
  if (mode === "semi_manual") Object.assign(msg, { heading_deg: field(div, "heading_deg"), speed_mps: field(div, "speed_mps") });
  if (mode === "follow_me") Object.assign(msg, { distance_m: field(div, "distance_m"), angle_deg: field(div, "angle_deg") });
  if (mode === "manual") Object.assign(msg, sticks.get(id));
  return msg;
}

function setStick(id, name, value) {
  const s = sticks.get(id); s[name] = value;
  const div = document.getElementById(`boat-${id}`);
  div.querySelector(`input[data-stick=${name}]`).value = value;
  div.querySelector(`[data-show=${name}]`).textContent = value;
  send({ type: "sticks", vessel: id, ...s });
}

function select(id) {
  selected = id;
  for (const d of boatsDiv.children) d.classList.toggle("selected", d.id === `boat-${id}`);
}

// Manual from the keyboard: arrows up/down the throttle by 5 %, left/right the handlebar by 3 deg
window.addEventListener("keydown", e => {
  if (!selected || e.target.tagName === "INPUT") return;
  const s = sticks.get(selected);
  if (!s) return;
  const keys = { ArrowUp: ["throttle_pct", 5], ArrowDown: ["throttle_pct", -5],
                 ArrowRight: ["handlebar_deg", 3], ArrowLeft: ["handlebar_deg", -3] };
  const k = keys[e.key];
  if (!k) return;
  e.preventDefault();
  const [name, step] = k, lim = name === "throttle_pct" ? [0, 100] : [-30, 30];
  setStick(selected, name, Math.max(lim[0], Math.min(lim[1], s[name] + step)));
});

function updatePanel(p) {
  const div = document.getElementById(`boat-${p.id}`);
  if (!div) return;
  for (const b of div.querySelectorAll("button[data-mode]")) b.classList.toggle("on", b.dataset.mode === p.mode);
  const age = p.state_age_s === null ? "none yet" : `${p.state_age_s.toFixed(1)} s`;
  div.querySelector("[data-show=status]").innerHTML =
    `mode ${p.mode} | state age ${age} | loss ${p.loss_pct.toFixed(1)} %` +
    (p.failsafe ? ' | <span class="failsafe">FAILSAFE</span>' : "");
  div.dataset.mode = p.mode;
  div.querySelector("[data-show=log]").innerHTML = p.commands.map(c =>
    `<div class="${c.result}" data-result="${c.result}">${c.t.toFixed(1)} ${c.by}: ${c.what} - ${c.result}</div>`).join("");
}

// -- replay controls (fleet view) -----------------------------------------------------------
document.getElementById("play").addEventListener("click", e => {
  const playing = e.target.textContent === "pause";
  e.target.textContent = playing ? "play" : "pause";
  send({ type: playing ? "pause" : "play" });
});
document.getElementById("speed").addEventListener("change", e => send({ type: "speed", speed: Number(e.target.value) }));
document.getElementById("slider").addEventListener("input", e => send({ type: "seek", t: Number(e.target.value) / 10 }));
window.addEventListener("resize", draw);
