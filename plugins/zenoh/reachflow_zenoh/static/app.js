// reachflow monitor: cards from server-sent events, no polling, no libraries.
"use strict";
const token = new URLSearchParams(location.search).get("token");
const query = token ? "?token=" + encodeURIComponent(token) : "";
const workcells = {};
const cards = document.getElementById("cards");
const link = document.getElementById("link");
const SUMMARY_KEYS = ["ended_by", "reaches", "predictions", "in_time_rate", "wrong_rate",
  "stops", "perception_stops", "tasks_completed", "paused_s"];

function el(tag, attrs, text) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (text !== undefined && text !== null) node.textContent = String(text);
  return node;
}
function svgEl(tag, attrs, text) {
  const node = document.createElementNS("http://www.w3.org/2000/svg", tag);
  for (const [k, v] of Object.entries(attrs || {})) node.setAttribute(k, v);
  if (text !== undefined) node.textContent = text;
  return node;
}
function fmt(v) {
  if (v === null || v === undefined) return "—";
  if (typeof v === "number") return Number.isInteger(v) ? String(v) : v.toFixed(2);
  if (typeof v === "object") return JSON.stringify(v);
  return String(v);
}

function topView(wc) {
  const svg = svgEl("svg", { class: "top", viewBox: "0 0 320 170" });
  const pts = [];
  for (const a of Object.values(wc.areas || {})) {
    pts.push([a.center[0] - a.radius, a.center[1] - a.radius], [a.center[0] + a.radius, a.center[1] + a.radius]);
  }
  for (const p of wc.track || []) pts.push(p);
  if (!pts.length) { svg.appendChild(svgEl("text", { x: 10, y: 20 }, "no areas or hand data yet")); return svg; }
  let [x0, y0, x1, y1] = [Infinity, Infinity, -Infinity, -Infinity];
  for (const [x, y] of pts) { x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); }
  const pad = 0.05, w = Math.max(x1 - x0, 0.1) + 2 * pad, h = Math.max(y1 - y0, 0.1) + 2 * pad;
  const s = Math.min(300 / h, 150 / w);
  // the workcell frame seen from above, the operator at the bottom: x up, y to the left
  const X = (x, y) => 10 + (y1 - y + pad) * s, Y = (x, y) => 160 - (x - x0 + pad) * s;
  const target = (wc.prediction || {}).target;
  for (const [name, a] of Object.entries(wc.areas || {})) {
    const cls = ["area", a.critical ? "critical" : "", name === target ? "target" : "", name === wc.area ? "here" : ""].join(" ");
    svg.appendChild(svgEl("circle", { class: cls, cx: X(a.center[0], a.center[1]), cy: Y(a.center[0], a.center[1]), r: Math.max(a.radius * s, 2), "data-area": name }));
    svg.appendChild(svgEl("text", { x: X(a.center[0], a.center[1]) + 2, y: Y(a.center[0], a.center[1]) - a.radius * s - 2 }, name));
  }
  const track = wc.track || [];
  if (track.length > 1) {
    svg.appendChild(svgEl("polyline", { class: "track", points: track.map(p => X(p[0], p[1]).toFixed(1) + "," + Y(p[0], p[1]).toFixed(1)).join(" ") }));
  }
  if (wc.hand) svg.appendChild(svgEl("circle", { class: "hand", cx: X(wc.hand[0], wc.hand[1]), cy: Y(wc.hand[0], wc.hand[1]), r: 4 }));
  return svg;
}

function card(name, wc) {
  const robot = wc.robot || {}, pred = wc.prediction || {};
  const node = el("section", { class: "card" + (wc.stale ? " stale" : ""), "data-workcell": name });
  const h = el("h2", {}, name);
  const status = wc.summary ? "ended" : wc.stale ? "stale" : (robot.state || "no robot");
  h.appendChild(el("span", { class: "badge " + status, "data-field": "status" }, status));
  node.appendChild(h);
  const dl = el("dl");
  const row = (label, value, field) => { dl.appendChild(el("dt", {}, label)); dl.appendChild(el("dd", { "data-field": field }, fmt(value))); };
  row("hand in", wc.area, "area");
  row("predicted", pred.target, "prediction");
  row("robot", robot.state, "robot-state");
  row("target", robot.target, "robot-target");
  row("hold reason", robot.hold_reason, "hold-reason");
  row("stops", robot.stops, "stops");
  row("last event t", wc.last_event_t, "last-event-t");
  node.appendChild(dl);
  const scores = Object.entries(pred.scores || {}).sort((a, b) => b[1] - a[1]);
  for (const [area, p] of scores) {
    const bar = el("div", { class: "bar" });
    bar.appendChild(el("span", { style: "width:4em" }, area));
    bar.appendChild(el("span", { class: "fill", style: "width:" + Math.round(p * 150) + "px" }));
    bar.appendChild(el("span", {}, (p * 100).toFixed(0) + " %"));
    node.appendChild(bar);
  }
  node.appendChild(topView(wc));
  if (wc.summary) {
    const s = el("div", { class: "summary", "data-field": "summary" });
    s.textContent = SUMMARY_KEYS.filter(k => k in wc.summary).map(k => k + ": " + fmt(wc.summary[k])).join(" · ");
    node.appendChild(s);
  }
  return node;
}

function render(names) {
  const empty = document.getElementById("empty");
  if (empty && Object.keys(workcells).length) empty.remove();
  for (const name of names) {
    const fresh = card(name, workcells[name]);
    const old = cards.querySelector('section[data-workcell="' + CSS.escape(name) + '"]');
    if (old) old.replaceWith(fresh); else cards.appendChild(fresh);
  }
}

function connect() {
  const source = new EventSource("/api/events" + query);
  source.addEventListener("open", () => { link.textContent = "live"; });
  source.addEventListener("error", () => { link.textContent = "reconnecting"; });
  source.addEventListener("state", (e) => {
    const state = JSON.parse(e.data).workcells;
    for (const k of Object.keys(workcells)) if (!(k in state)) delete workcells[k];
    Object.assign(workcells, state);
    cards.querySelectorAll("section[data-workcell]").forEach(n => { if (!(n.dataset.workcell in state)) n.remove(); });
    render(Object.keys(state).sort());
  });
  source.addEventListener("workcells", (e) => {
    const changed = JSON.parse(e.data).workcells;
    Object.assign(workcells, changed);
    render(Object.keys(changed).sort());
  });
}
connect();
