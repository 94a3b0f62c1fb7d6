// The live page of `firewatch run --serve` / `firewatch cot --serve`:
// draws each picture (/events, server-sent events) as SVG in local metres
// round the mission's origin, north up, with a 1-2-5 grid and a scale bar.
"use strict";

const NS = "http://www.w3.org/2000/svg";
const COALITION = ["#ffd000", "#40a0ff", "#ff60d0", "#80ff80", "#ff9040", "#c080ff"];
const map = document.getElementById("map");
let updates = 0;
let lastUpdate = 0;

function el(name, attrs, parent) {
  const e = document.createElementNS(NS, name);
  for (const k in attrs) e.setAttribute(k, attrs[k]);
  if (parent) parent.appendChild(e);
  return e;
}

// Degrees to local metres (east, north) round the origin: an
// equirectangular projection, within a metre over a 10 km field.
function projector(origin) {
  const [lat0, lon0] = origin;
  const ky = 111132.95, kx = 111319.49 * Math.cos(lat0 * Math.PI / 180);
  return (lat, lon) => [(lon - lon0) * kx, (lat - lat0) * ky];
}

function niceStep(span) {
  const raw = span / 8, p = Math.pow(10, Math.floor(Math.log10(raw)));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}

function coalitionColour(k) {
  return k === null || k === undefined ? "#cccccc" : COALITION[k % COALITION.length];
}

function draw(p) {
  const xy = projector(p.origin);
  const pts = [];
  p.perimeter.forEach(r => r.forEach(([a, b]) => pts.push(xy(a, b))));
  p.zones.forEach(z => { const [x, y] = xy(z.lat, z.lon); pts.push([x - z.radius_m, y - z.radius_m], [x + z.radius_m, y + z.radius_m]); });
  p.sectors.forEach(s => pts.push(xy(s.lat, s.lon)));
  p.staging.forEach(([a, b]) => pts.push(xy(a, b)));
  p.drones.forEach(d => pts.push(xy(d.lat, d.lon)));
  if (pts.length === 0) return;
  let [x0, y0, x1, y1] = [Infinity, Infinity, -Infinity, -Infinity];
  pts.forEach(([x, y]) => { x0 = Math.min(x0, x); y0 = Math.min(y0, y); x1 = Math.max(x1, x); y1 = Math.max(y1, y); });
  const pad = Math.max(200, 0.05 * Math.max(x1 - x0, y1 - y0));
  x0 -= pad; y0 -= pad; x1 += pad; y1 += pad;
  const w = x1 - x0, h = y1 - y0, size = Math.max(w, h) / 90;
  // SVG y grows downwards: draw at (x, -y).
  map.setAttribute("viewBox", `${x0} ${-y1} ${w} ${h}`);
  map.replaceChildren();
  const step = niceStep(Math.max(w, h));
  const grid = el("g", { class: "grid-lines" }, map);
  for (let x = Math.ceil(x0 / step) * step; x <= x1; x += step) el("line", { class: "grid", x1: x, x2: x, y1: -y1, y2: -y0 }, grid);
  for (let y = Math.ceil(y0 / step) * step; y <= y1; y += step) el("line", { class: "grid", y1: -y, y2: -y, x1: x0, x2: x1 }, grid);
  p.perimeter.forEach(r => el("polygon", { class: "perimeter", points: r.map(([a, b]) => { const [x, y] = xy(a, b); return `${x},${-y}`; }).join(" ") }, map));
  p.zones.forEach(z => {
    const gap = p.sectors.some(s => s.coalition === z.coalition && s.observer === null);
    const [x, y] = xy(z.lat, z.lon);
    el("circle", { class: "zone" + (gap ? " gap" : ""), cx: x, cy: -y, r: z.radius_m, "data-coalition": z.coalition }, map);
  });
  p.staging.forEach(([a, b]) => { const [x, y] = xy(a, b); el("rect", { class: "staging", x: x - size / 2, y: -y - size / 2, width: size, height: size }, map); });
  p.sectors.forEach(s => {
    const [x, y] = xy(s.lat, s.lon), r = size * 0.8;
    const name = String.fromCharCode(65 + s.coalition) + (s.sector + 1);
    const g = el("g", { class: "sector-mark" }, map);
    el("path", { class: "sector " + (s.observer === null ? "uncovered" : "covered"), "data-sector": name, d: `M${x},${-y - r}L${x + r},${-y}L${x},${-y + r}L${x - r},${-y}Z` }, g);
    el("text", { class: "label", x: x + r * 1.2, y: -y + r * 1.6, "font-size": size * 1.3 }, g).textContent = name;
  });
  p.drones.forEach(d => {
    const c = coalitionColour(d.coalition);
    if (d.track.length > 1) el("polyline", { class: "track", stroke: c, points: d.track.map(([a, b]) => { const [x, y] = xy(a, b); return `${x},${-y}`; }).join(" ") }, map);
  });
  p.drones.forEach(d => {
    const [x, y] = xy(d.lat, d.lon), c = coalitionColour(d.coalition);
    const g = el("g", { class: "drone " + (d.duty || "unknown") + (d.lost ? " lost" : ""), "data-id": d.system_id, transform: `translate(${x},${-y})` }, map);
    if (d.airframe === "fixed_wing") {
      el("path", { d: `M0,${-size * 1.4}L${size},${size}L0,${size * 0.4}L${-size},${size}Z`, fill: c, transform: `rotate(${d.course_deg})` }, g);
    } else {
      el("circle", { r: size * 0.7, fill: c }, g);
    }
    el("text", { class: "label", x: size * 1.3, y: -size * 0.4, "font-size": size * 1.2 }, g).textContent = d.callsign;
  });
  // Scale bar: one grid step, bottom left.
  const sb = el("g", { class: "scale" }, map), sx = x0 + pad * 0.5, sy = -(y0 + pad * 0.4);
  el("line", { x1: sx, x2: sx + step, y1: sy, y2: sy }, sb);
  el("line", { x1: sx, x2: sx, y1: sy - size * 0.6, y2: sy + size * 0.6 }, sb);
  el("line", { x1: sx + step, x2: sx + step, y1: sy - size * 0.6, y2: sy + size * 0.6 }, sb);
  el("text", { class: "label", x: sx, y: sy - size, "font-size": size * 1.4 }, sb).textContent =
    (step >= 1000 ? `${step / 1000} km` : `${step} m`) + ` (grid ${step >= 1000 ? step / 1000 + " km" : step + " m"})`;
}

function side(p) {
  const s = p.summary;
  const set = (id, v) => { document.getElementById(id).textContent = v; };
  set("s-t", `${p.t_s.toFixed(0)} s`);
  set("s-drones", `${s.drones} / ${s.airborne} / ${s.lost}`);
  set("s-covered", `${s.covered} of ${s.sectors}`);
  set("s-full", s.full_coverage_s === null ? "not yet" : `${s.full_coverage_s.toFixed(0)} s`);
  set("s-closest", s.closest_m === null ? "–" : `${s.closest_m.toFixed(1)} m`);
  set("s-perimeter", `${s.perimeter_updates} (update ${p.perimeter_update})`);
  const ul = document.getElementById("alerts");
  ul.replaceChildren();
  if (p.alerts.length === 0) {
    const li = document.createElement("li"); li.className = "none"; li.textContent = "none"; ul.appendChild(li);
  }
  p.alerts.forEach(a => {
    const li = document.createElement("li"); li.className = "alert " + a.kind; li.textContent = a.text; ul.appendChild(li);
  });
  const t1 = Math.max(p.t_s, 1), line = [];
  let last = 0;
  p.coverage.forEach(([t, f]) => { line.push(`${t / t1 * 300},${100 - last * 100}`, `${t / t1 * 300},${100 - f * 100}`); last = f; });
  line.push(`300,${100 - last * 100}`);
  document.querySelector("#timeline polyline").setAttribute("points", line.join(" "));
}

function show(p) {
  draw(p);
  side(p);
  updates += 1;
  lastUpdate = Date.now();
  document.getElementById("updates").textContent = updates;
  const st = document.getElementById("status");
  st.className = "";
  st.textContent = `live: ${p.drones.length} drones, ${p.sectors.length} sectors, t = ${p.t_s.toFixed(0)} s`;
}

const source = new EventSource("/events");
source.addEventListener("picture", ev => show(JSON.parse(ev.data)));
setInterval(() => {
  if (lastUpdate && Date.now() - lastUpdate > 3000) {
    const st = document.getElementById("status");
    st.className = "stale";
    st.textContent = `no update for ${((Date.now() - lastUpdate) / 1000).toFixed(0)} s`;
  }
}, 1000);
