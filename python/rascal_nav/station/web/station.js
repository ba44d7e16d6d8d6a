// The rascal-nav ground station: Foxglove's WebSocket protocol (subprotocol
// foxglove.sdk.v1) to the live link; draws the station's JSON channels and sends the
// operator's goal, teleop and services. See docs/station.md.
"use strict";

const TELEOP_HZ = 10;
const SPEED = 0.5, TURN = 0.8;  // m/s, rad/s at full deflection
const S = {
  ws: null, channels: {}, subs: {}, services: {}, nextId: 1, calls: {},
  clientChannels: {}, map: null, mapImage: null, rover: null, plan: [], rocks: [],
  drive: { v: 0, omega: 0, active: false }, keys: new Set(), tookOver: false, latencies: [],
};
window.station = S;  // for tests and the console

function log(text, cls) {
  const li = document.createElement("li");
  li.textContent = new Date().toLocaleTimeString() + " " + text;
  if (cls) li.className = cls;
  const ul = document.getElementById("log");
  ul.prepend(li);
  while (ul.children.length > 50) ul.lastChild.remove();
}

async function connect() {
  let port = Number(location.port) - 1;
  try { port = (await (await fetch("config.json")).json()).ws_port; } catch (e) { /* default */ }
  const ws = new WebSocket(`ws://${location.hostname}:${port}`, ["foxglove.sdk.v1"]);
  ws.binaryType = "arraybuffer";
  S.ws = ws;
  ws.onopen = () => { setLink(true); advertise(); };
  ws.onclose = () => { setLink(false); S.channels = {}; S.subs = {}; setTimeout(connect, 1000); };
  ws.onmessage = (ev) => (typeof ev.data === "string" ? onText(JSON.parse(ev.data)) : onBinary(ev.data));
}

function setLink(up) {
  const el = document.getElementById("link");
  el.textContent = up ? "linked" : "no link";
  el.className = up ? "good" : "bad";
}

function onText(m) {
  if (m.op === "advertise") {
    const wanted = [];
    for (const c of m.channels) {
      S.channels[c.id] = c;
      if (c.topic.startsWith("/station/")) {
        const id = S.nextId++;
        S.subs[id] = c.topic;
        wanted.push({ id, channelId: c.id });
      }
    }
    if (wanted.length) S.ws.send(JSON.stringify({ op: "subscribe", subscriptions: wanted }));
  } else if (m.op === "advertiseServices") {
    for (const s of m.services) S.services[s.name] = s.id;
  } else if (m.op === "status") {
    log(m.message, m.level >= 2 ? "error" : "");
  } else if (m.op === "serviceCallFailure") {
    log(`service failed: ${m.message}`, "error");
  }
}

function onBinary(buf) {
  const view = new DataView(buf);
  const op = view.getUint8(0);
  if (op === 1) {
    const topic = S.subs[view.getUint32(1, true)];
    if (!topic) return;
    const text = new TextDecoder().decode(new Uint8Array(buf, 13));
    handle(topic, JSON.parse(text));
  } else if (op === 3) {
    const call = view.getUint32(5, true);
    const name = S.calls[call];
    delete S.calls[call];
    if (name) log(`${name}: done`);
  }
}

function handle(topic, m) {
  if (topic === "/station/rover") {
    S.rover = m;
    set("state", m.state); set("mode", m.mode);
    set("reason", m.guard ? `(${m.guard})` : (m.reason ? `(${m.reason})` : ""));
    set("speed", m.v.toFixed(2));
    set("sigma", m.sigma_m == null ? "-" : m.sigma_m.toFixed(2));
    set("collected", m.collected);
    // What the navigator found degraded; what stops it, in red.
    const health = m.health || [];
    set("health", health.length ? health.join(", ") : "ok");
    const el = document.getElementById("health");
    el.className = (m.holding || []).length ? "bad" : (health.length ? "warn" : "ok");
    if (m.sensed_wall) {
      const ms = Math.max(0, Date.now() - m.sensed_wall * 1000);
      set("latency", ms.toFixed(0));
      S.latencies.push(ms);  // sensor frame taken -> drawn here (benches/station.py reads them)
      if (S.latencies.length > 20000) S.latencies.shift();
    }
    document.getElementById("stop").classList.toggle("latched", m.mode === "stopped");
    draw();
  } else if (topic === "/station/map") {
    const img = new Image();
    img.onload = () => { S.mapImage = colour(img); S.map = m; draw(); };
    img.src = "data:image/png;base64," + m.png;
  } else if (topic === "/station/plan") {
    S.plan = m.xy; draw();
  } else if (topic === "/station/rocks") {
    S.rocks = m.rocks; set("rocks", m.rocks.length); draw();
  } else if (topic === "/station/camera") {
    document.getElementById("camera").src = "data:image/jpeg;base64," + m.jpeg;
  }
}

function set(id, value) { document.getElementById(id).textContent = value; }

// The map's PNG holds the costs themselves (Nav2's values); colour them once per map:
// free light, rising cost darker, inscribed and lethal near black, unknown blue-grey.
const PALETTE = (() => {
  const p = new Uint8ClampedArray(256 * 4);
  for (let c = 0; c < 256; c++) {
    let rgb = [235 - Math.floor(c * 200 / 254), 235 - Math.floor(c * 200 / 254), 235 - Math.floor(c * 200 / 254)];
    if (c >= 253) rgb = [30, 30, 30];
    if (c === 255) rgb = [120, 130, 150];
    p.set([...rgb, 255], c * 4);
  }
  return p;
})();
function colour(img) {
  const c = document.createElement("canvas");
  c.width = img.width; c.height = img.height;
  const g = c.getContext("2d");
  g.drawImage(img, 0, 0);
  const data = g.getImageData(0, 0, c.width, c.height), px = data.data;
  for (let k = 0; k < px.length; k += 4) px.set(PALETTE.subarray(px[k] * 4, px[k] * 4 + 4), k);
  g.putImageData(data, 0, 0);
  return c;
}

// The map: canvas pixels <-> the navigator's map frame (odom), north up.
function frame() {
  const c = document.getElementById("map"), m = S.map;
  if (!m) return null;
  const w = m.width * m.resolution, h = m.height * m.resolution;
  const scale = Math.min(c.width / w, c.height / h);
  return {
    toPx: (x, y) => [(x - m.origin[0]) * scale, c.height - (y - m.origin[1]) * scale],
    toMap: (px, py) => [px / scale + m.origin[0], (c.height - py) / scale + m.origin[1]],
    scale, w, h,
  };
}

function draw() {
  const c = document.getElementById("map"), g = c.getContext("2d"), f = frame();
  g.clearRect(0, 0, c.width, c.height);
  if (!f) return;
  if (S.mapImage) g.drawImage(S.mapImage, 0, c.height - f.h * f.scale, f.w * f.scale, f.h * f.scale);
  if (S.plan.length) {
    g.strokeStyle = "#00e5ff"; g.lineWidth = 2; g.beginPath();
    S.plan.forEach(([x, y], k) => { const [px, py] = f.toPx(x, y); k ? g.lineTo(px, py) : g.moveTo(px, py); });
    g.stroke();
  }
  for (const r of S.rocks) {
    const [px, py] = f.toPx(r.x, r.y);
    g.fillStyle = r.colour; g.strokeStyle = r.state === "collected" ? "#fff" : "#000";
    g.beginPath(); g.arc(px, py, 5, 0, 2 * Math.PI); g.fill(); g.stroke();
  }
  const r = S.rover;
  if (r && r.x != null) {
    const [px, py] = f.toPx(r.x, r.y);
    g.save(); g.translate(px, py); g.rotate(-r.heading);
    g.fillStyle = r.mode === "stopped" ? "#ff1744" : (r.mode === "teleop" ? "#ffb300" : "#76ff03");
    g.beginPath(); g.moveTo(10, 0); g.lineTo(-7, 6); g.lineTo(-7, -6); g.closePath(); g.fill();
    g.restore();
    if (r.goal) {
      const [gx, gy] = f.toPx(r.goal.x, r.goal.y);
      g.strokeStyle = "#ff4081"; g.lineWidth = 2; g.beginPath(); g.arc(gx, gy, 7, 0, 2 * Math.PI); g.stroke();
    }
  }
  S.drawn = (S.drawn || 0) + 1;
}

// Sending.

function advertise() {
  const channels = [
    { id: 1, topic: "/goal_pose", encoding: "json", schemaName: "geometry_msgs/msg/PoseStamped" },
    { id: 2, topic: "/cmd_vel/teleop", encoding: "json", schemaName: "geometry_msgs/msg/Twist" },
  ];
  S.clientChannels = { goal: 1, teleop: 2 };
  S.ws.send(JSON.stringify({ op: "advertise", channels }));
}

function publish(channel, message) {
  if (!S.ws || S.ws.readyState !== 1) return false;
  const body = new TextEncoder().encode(JSON.stringify(message));
  const buf = new Uint8Array(5 + body.length);
  const view = new DataView(buf.buffer);
  view.setUint8(0, 1); view.setUint32(1, channel, true); buf.set(body, 5);
  S.ws.send(buf);
  return true;
}

function call(name) {
  const id = S.services[name];
  if (id === undefined || !S.ws || S.ws.readyState !== 1) { log(`${name}: no link`, "error"); return; }
  const callId = S.nextId++;
  S.calls[callId] = name;
  const enc = new TextEncoder().encode("json"), body = new TextEncoder().encode("{}");
  const buf = new Uint8Array(13 + enc.length + body.length), view = new DataView(buf.buffer);
  view.setUint8(0, 2); view.setUint32(1, id, true); view.setUint32(5, callId, true);
  view.setUint32(9, enc.length, true); buf.set(enc, 13); buf.set(body, 13 + enc.length);
  S.ws.send(buf);
}

function sendGoal(x, y) {
  const now = Date.now();
  publish(S.clientChannels.goal, {
    header: { stamp: { sec: Math.floor(now / 1000), nanosec: (now % 1000) * 1e6 }, frame_id: "odom" },
    pose: { position: { x, y, z: 0 }, orientation: { x: 0, y: 0, z: 0, w: 1 } },
  });
  log(`goal (${x.toFixed(1)}, ${y.toFixed(1)}) sent`);
}

document.getElementById("map").addEventListener("click", (ev) => {
  const f = frame();
  if (!f) return;
  const c = ev.target, rect = c.getBoundingClientRect();
  const px = (ev.clientX - rect.left) * c.width / rect.width, py = (ev.clientY - rect.top) * c.height / rect.height;
  const [x, y] = f.toMap(px, py);
  sendGoal(x, y);
});

// Driving: while a key is held or the pad is pressed (the dead-man: let go, it stops).
function setDrive(v, omega, active) {
  if (active && !S.tookOver) { call("takeover"); S.tookOver = true; }
  S.drive = { v, omega, active };
  if (!active) publish(S.clientChannels.teleop, twist(0, 0));
}
function twist(v, omega) { return { linear: { x: v, y: 0, z: 0 }, angular: { x: 0, y: 0, z: omega } }; }
setInterval(() => { if (S.drive.active) publish(S.clientChannels.teleop, twist(S.drive.v, S.drive.omega)); }, 1000 / TELEOP_HZ);

const KEYS = { ArrowUp: [1, 0], KeyW: [1, 0], ArrowDown: [-1, 0], KeyS: [-1, 0],
               ArrowLeft: [0, 1], KeyA: [0, 1], ArrowRight: [0, -1], KeyD: [0, -1] };
function keysDrive() {
  let v = 0, w = 0;
  for (const k of S.keys) { v += KEYS[k][0]; w += KEYS[k][1]; }
  setDrive(Math.sign(v) * SPEED, Math.sign(w) * TURN, S.keys.size > 0);
}
window.addEventListener("keydown", (ev) => {
  if (ev.code === "Space") { ev.preventDefault(); stop(); return; }
  if (!(ev.code in KEYS) || ev.repeat) return;
  ev.preventDefault(); S.keys.add(ev.code); keysDrive();
});
window.addEventListener("keyup", (ev) => { if (ev.code in KEYS) { S.keys.delete(ev.code); keysDrive(); } });
window.addEventListener("blur", () => { S.keys.clear(); setDrive(0, 0, false); });

const pad = document.getElementById("pad"), knob = document.getElementById("knob");
function padMove(ev) {
  const r = pad.getBoundingClientRect();
  const dx = (ev.clientX - r.left - r.width / 2) / (r.width / 2), dy = (ev.clientY - r.top - r.height / 2) / (r.height / 2);
  const cx = Math.max(-1, Math.min(1, dx)), cy = Math.max(-1, Math.min(1, dy));
  knob.style.left = `${55 + cx * 55}px`; knob.style.top = `${55 + cy * 55}px`;
  setDrive(-cy * SPEED, -cx * TURN, true);
}
pad.addEventListener("pointerdown", (ev) => { pad.setPointerCapture(ev.pointerId); padMove(ev); });
pad.addEventListener("pointermove", (ev) => { if (ev.buttons) padMove(ev); });
const padUp = () => { knob.style.left = "55px"; knob.style.top = "55px"; setDrive(0, 0, false); };
pad.addEventListener("pointerup", padUp);
pad.addEventListener("pointercancel", padUp);

function stop() { S.keys.clear(); setDrive(0, 0, false); call("stop"); }
document.getElementById("stop").addEventListener("click", stop);
document.getElementById("resume").addEventListener("click", () => call("resume"));
document.getElementById("takeover").addEventListener("click", () => { call("takeover"); S.tookOver = true; });
document.getElementById("release").addEventListener("click", () => { call("release"); S.tookOver = false; });
document.getElementById("cancel").addEventListener("click", () => call("cancel_goal"));

connect();
