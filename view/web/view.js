// convoy view: the built-in page. Speaks the Foxglove WebSocket protocol to the server that
// serves it (subprotocol foxglove.websocket.v1), subscribes to /convoy/robots and
// /convoy/events, and draws the convoy in the plane (robots, their trails and references) and
// every follower's distance error e_d over time. No libraries.
"use strict";

const plane = document.getElementById("plane");
const errorsCanvas = document.getElementById("errors");
const statusLine = document.getElementById("status");
const eventsBox = document.getElementById("events");
const COLORS = { leader: "#e05050", follower: "#5080e0", out: "#888888" };
const TRAIL = 600;       // points of trail kept per robot
const ERROR_WINDOW_S = 30;

const state = { robots: [], trails: new Map(), errors: new Map(), t_s: 0, ticks: 0 };
window.convoyView = state; // for tests and the curious

function connect() {
  const ws = new WebSocket(`ws://${location.host}/`, ["foxglove.websocket.v1"]);
  ws.binaryType = "arraybuffer";
  const topicOf = new Map(); // subscription id -> topic
  ws.onopen = () => { statusLine.textContent = "connected, waiting for the run"; };
  ws.onclose = () => {
    statusLine.textContent = state.ticks > 0 ? `run over at t = ${state.t_s.toFixed(2)} s`
                                             : "no server (is a convoy launch --view running?)";
  };
  ws.onmessage = (message) => {
    if (typeof message.data === "string") {
      const op = JSON.parse(message.data);
      if (op.op === "serverInfo") document.getElementById("server").textContent = op.name;
      if (op.op === "advertise") {
        const subscriptions = [];
        for (const channel of op.channels) {
          if (channel.topic === "/convoy/robots" || channel.topic === "/convoy/events") {
            const id = subscriptions.length + 1;
            topicOf.set(id, channel.topic);
            subscriptions.push({ id, channelId: channel.id });
          }
        }
        ws.send(JSON.stringify({ op: "subscribe", subscriptions }));
      }
      return;
    }
    const view = new DataView(message.data);
    if (view.getUint8(0) !== 1) return; // Message Data only
    const topic = topicOf.get(view.getUint32(1, true));
    const payload = JSON.parse(new TextDecoder().decode(new Uint8Array(message.data, 13)));
    if (topic === "/convoy/robots") onRobots(payload);
    if (topic === "/convoy/events") onEvent(payload);
  };
}

function onRobots(message) {
  state.robots = message.robots;
  state.t_s = message.t_s;
  state.ticks += 1;
  statusLine.textContent = `t = ${message.t_s.toFixed(2)} s, ${message.robots.length} robots`;
  for (const robot of message.robots) {
    if (!state.trails.has(robot.id)) state.trails.set(robot.id, []);
    const trail = state.trails.get(robot.id);
    trail.push([robot.x_m, robot.y_m]);
    if (trail.length > TRAIL) trail.shift();
    if (robot.role === "follower") {
      if (!state.errors.has(robot.id)) state.errors.set(robot.id, []);
      state.errors.get(robot.id).push([message.t_s, robot.error1]);
    }
  }
  requestAnimationFrame(draw);
}

function onEvent(event) {
  const robot = event.robot_id ? ` robot ${event.robot_id}` : "";
  eventsBox.textContent += `t=${event.t_s.toFixed(2)} ${event.kind}${robot} ${event.detail}\n`;
  eventsBox.scrollTop = eventsBox.scrollHeight;
}

// The follower's reference pose at eta* = (d, alpha, theta) behind its leader (Eq. 3-5 inverted).
function followerReference(leader, robot) {
  const beta = robot.ref3 - robot.ref2;
  return [leader.x_m - robot.ref1 * Math.cos(beta), leader.y_m - robot.ref1 * Math.sin(beta)];
}

function draw() {
  const ctx = plane.getContext("2d");
  ctx.clearRect(0, 0, plane.width, plane.height);
  const points = [];
  for (const trail of state.trails.values()) points.push(...trail);
  if (points.length === 0) return;
  let [minX, maxX, minY, maxY] = [Infinity, -Infinity, Infinity, -Infinity];
  for (const [x, y] of points) {
    minX = Math.min(minX, x); maxX = Math.max(maxX, x);
    minY = Math.min(minY, y); maxY = Math.max(maxY, y);
  }
  // At least 3 m across, so that the first points do not blow the robots up.
  const grow = (low, high) => {
    const missing = Math.max(0, 3 - (high - low)) / 2;
    return [low - missing, high + missing];
  };
  [minX, maxX] = grow(minX, maxX);
  [minY, maxY] = grow(minY, maxY);
  const margin = 0.5;
  const scale = Math.min(plane.width / (maxX - minX + 2 * margin),
                         plane.height / (maxY - minY + 2 * margin));
  const toCanvas = (x, y) => [(x - minX + margin) * scale,
                              plane.height - (y - minY + margin) * scale];
  const byId = new Map(state.robots.map((r) => [r.id, r]));
  for (const [id, trail] of state.trails) {
    const robot = byId.get(id);
    ctx.strokeStyle = (robot ? COLORS[robot.role] : "#888") + "80";
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    trail.forEach(([x, y], i) => { const [u, v] = toCanvas(x, y); i ? ctx.lineTo(u, v) : ctx.moveTo(u, v); });
    ctx.stroke();
  }
  for (const robot of state.robots) {
    const color = COLORS[robot.role] || "#888";
    const [u, v] = toCanvas(robot.x_m, robot.y_m);
    const half = Math.max(6, 0.15 * scale);  // the paper's robots: about 0.3 m across
    ctx.save();
    ctx.translate(u, v); ctx.rotate(-robot.theta_rad);
    ctx.fillStyle = color;
    ctx.fillRect(-half, -half, 2 * half, 2 * half);
    ctx.fillStyle = "#fff";
    ctx.fillRect(half - 3, -2, 6, 4); // heading mark
    ctx.restore();
    ctx.fillStyle = "#fff"; ctx.font = "12px sans-serif";
    const mode = robot.mode && robot.mode !== "running" ? ` ${robot.mode}` : "";
    ctx.fillText(`${robot.id}${mode}`, u + half + 3, v - half);
    if (mode) { // braked or lost: an amber frame
      ctx.strokeStyle = "#f0b030"; ctx.lineWidth = 2;
      ctx.strokeRect(u - half - 3, v - half - 3, 2 * half + 6, 2 * half + 6);
    }
  }
  // The references on top: where each robot should be (converged: on the robot).
  for (const robot of state.robots) {
    let reference = null;
    if (robot.role === "leader") reference = [robot.ref1, robot.ref2];
    if (robot.role === "follower" && byId.has(robot.leader_id)) {
      reference = followerReference(byId.get(robot.leader_id), robot);
    }
    if (!reference) continue;
    const [u, v] = toCanvas(...reference);
    ctx.strokeStyle = "#fff"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.arc(u, v, 7, 0, 2 * Math.PI); ctx.stroke();
  }
  drawErrors();
}

function drawErrors() {
  const ctx = errorsCanvas.getContext("2d");
  const { width, height } = errorsCanvas;
  ctx.clearRect(0, 0, width, height);
  ctx.fillStyle = "#9ab"; ctx.font = "12px sans-serif";
  ctx.fillText("distance error e_d [m] per follower", 8, 14);
  const t1 = state.t_s, t0 = Math.max(0, t1 - ERROR_WINDOW_S);
  let bound = 1e-3;
  for (const series of state.errors.values()) {
    for (const [t, e] of series) if (t >= t0 && Number.isFinite(e)) bound = Math.max(bound, Math.abs(e));
  }
  const x = (t) => 40 + (width - 50) * (t - t0) / Math.max(1e-9, t1 - t0);
  const y = (e) => height / 2 - (height / 2 - 20) * e / bound;
  ctx.strokeStyle = "#445"; ctx.beginPath(); ctx.moveTo(40, y(0)); ctx.lineTo(width - 10, y(0)); ctx.stroke();
  ctx.fillText(`${bound.toExponential(1)}`, 2, y(bound) + 4);
  ctx.fillText(`${(-bound).toExponential(1)}`, 2, y(-bound) + 4);
  let hue = 200;
  for (const [id, series] of state.errors) {
    ctx.strokeStyle = `hsl(${hue}, 70%, 60%)`; hue = (hue + 47) % 360;
    ctx.beginPath();
    let started = false;
    for (const [t, e] of series) {
      if (t < t0 || !Number.isFinite(e)) continue;
      started ? ctx.lineTo(x(t), y(e)) : ctx.moveTo(x(t), y(e));
      started = true;
    }
    ctx.stroke();
    ctx.fillStyle = ctx.strokeStyle;
    const last = series[series.length - 1];
    if (last) ctx.fillText(`robot ${id}`, Math.min(width - 60, x(last[0]) + 4), y(last[1]));
  }
}

connect();
