// vivrig monitor page. Every value from the run goes into the page as text (textContent),
// never as markup. State for tests and for the curious: window.vivrig.
"use strict";
const GROUPS = [
  { title: "cross-flow position", unit: "m", channels: ["y", "y_cmd"], limits: ["soft_travel", "hard_travel"] },
  { title: "lift, both load cells", unit: "N", channels: ["lift_a", "lift_b"] },
  { title: "drag", unit: "N", channels: ["drag"] },
  { title: "velocity command", unit: "m/s", channels: ["v_cmd"], limits: ["max_velocity"] },
  { title: "in-line position", unit: "m", channels: ["x", "x_cmd"],
    limits: ["inline_soft_travel", "inline_hard_travel"] },
  { title: "in-line velocity command", unit: "m/s", channels: ["vx_cmd"], limits: ["max_velocity"] },
];
const COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
const state = { frames: 0, header: null, centres: null, mins: {}, maxs: {}, charts: {}, window: 10,
                allowStop: false, connected: false, drawnAt: 0, latency: [],
                // counted, not timed: each frame's run time, the frame that first carried a trip,
                // the draws made before it arrived and the draw that first showed its banner
                runTimes: [], tripFrame: null, draws: 0, tripDraw: null, bannerDraw: null };
window.vivrig = state;

function text(el, s) { el.textContent = s; }
function fmt(x) { return x === null || x === undefined ? "—" : Math.abs(x) >= 1e4 || (Math.abs(x) < 1e-3 && x !== 0) ? x.toExponential(3) : x.toPrecision(4); }

function groupsFor(h) {
  const used = new Set(GROUPS.flatMap(g => g.channels).concat(["t"]));
  const rest = h.channels.filter(c => !used.has(c))
    .map(c => ({ title: c, unit: h.units[c] || "", channels: [c], small: true, levels: (h.levels || {})[c] }));
  return GROUPS.filter(g => g.channels.some(c => h.channels.includes(c))).concat(rest);
}

// Ticks a reader can read: the decimals the tick step needs to be written exactly (a step of
// 2.5 writes 12.5, never a rounded 13), exponents only for very large or small values; a range
// that is a single value (a constant tow speed) is widened around it, never drawn at a lone
// "0" tick.
function decimalsOf(step) {
  let d = Math.max(0, -Math.floor(Math.log10(step)));
  while (d < 6 && Math.abs(step * 10 ** d - Math.round(step * 10 ** d)) > 1e-6) d += 1;
  return d;
}
function tickText(v, step) {
  if (v === null || !isFinite(v)) return "";
  const big = Math.max(Math.abs(v), Math.abs(step));
  if (big >= 1e5 || (step !== 0 && Math.abs(step) < 1e-4)) return v.toExponential(1);
  const dec = step > 0 ? decimalsOf(step) : 3;
  return (Math.abs(v) < step / 2 ? 0 : v).toFixed(dec);
}
function paddedRange(lo, hi) {
  if (lo === null || hi === null || !isFinite(lo) || !isFinite(hi)) return [-1, 1];
  const span = hi - lo;
  const pad = span > 0 ? span * 0.08 : hi !== 0 ? Math.abs(hi) * 0.1 : 1;  // all zero: ±1
  return [lo - pad, hi + pad];
}
function valueAxis(g) {
  if (g.levels) {  // a discrete channel: one tick per named level
    return { size: 90, space: 12, splits: () => g.levels.map((_, i) => i), values: (u, splits) => splits.map(i => g.levels[i] || "") };
  }
  return { size: 72, space: 18, values: (u, splits, ax, space, incr) => splits.map(v => tickText(v, incr)) };
}

function makeChart(g, h) {
  const series = [{}];
  const bands = [];
  const paths = g.levels ? uPlot.paths.stepped({ align: 1 }) : undefined;
  g.channels.filter(c => h.channels.includes(c)).forEach((c, i) => {
    const col = COLORS[i % COLORS.length];
    series.push({ label: `${c} min [${h.units[c] || ""}]`, stroke: col, width: 1, paths });
    series.push({ label: `${c} max`, stroke: col, width: 1, paths });
    bands.push({ series: [series.length - 1, series.length - 2], fill: col + "33" });
  });
  for (const name of g.limits || []) {
    const v = h.limits[name];
    if (v === undefined || v === null) continue;
    series.push({ label: `+${name}`, stroke: "#000", dash: [4, 4], width: 1 });
    series.push({ label: `−${name}`, stroke: "#000", dash: [4, 4], width: 1 });
  }
  const div = document.createElement("div");
  document.getElementById("charts").appendChild(div);
  const unit = g.levels ? "phase" : g.unit || "–";
  const y = g.levels ? { range: () => [-0.5, g.levels.length - 0.5] } : { range: (u, lo, hi) => paddedRange(lo, hi) };
  const opts = { title: `${g.title} [${unit}]`, width: Math.min(1100, window.innerWidth - 40),
                 height: g.levels ? 210 : g.small ? 170 : 210, series, bands, scales: { x: { time: false }, y },
                 axes: [{ label: "run time [s]", values: (u, splits, ax, space, incr) => splits.map(v => tickText(v, incr)) },
                        valueAxis(g)] };
  return { plot: new uPlot(opts, [[]].concat(series.slice(1).map(() => [])), div), group: g };
}

function draw() {
  const h = state.header;
  if (!h) return;
  state.draws += 1;
  if (!Object.keys(state.charts).length) {
    for (const g of groupsFor(h)) state.charts[g.title] = makeChart(g, h);
  }
  for (const { plot, group } of Object.values(state.charts)) {
    const cols = [Array.from(state.centres)];
    for (const c of group.channels.filter(c => h.channels.includes(c))) {
      cols.push(Array.from(state.mins[c], v => Number.isNaN(v) ? null : v));
      cols.push(Array.from(state.maxs[c], v => Number.isNaN(v) ? null : v));
    }
    for (const name of group.limits || []) {
      const v = h.limits[name];
      if (v === undefined || v === null) continue;
      cols.push(cols[0].map(() => v));
      cols.push(cols[0].map(() => -v));
    }
    plot.setData(cols);
  }
  const nums = document.getElementById("numbers");
  nums.replaceChildren(...h.channels.map(c => {
    const d = document.createElement("div");
    d.dataset.channel = c;
    const level = (h.levels || {})[c];
    text(d, level ? `${c} = ${level[h.latest[c]] ?? fmt(h.latest[c])}` : `${c} = ${fmt(h.latest[c])} ${h.units[c] || ""}`);
    return d;
  }));
  const st = h.steady || {};
  text(document.getElementById("steady"), st.cycles
    ? `per cycle (Eqs. 1–7), ${st.cycles} steady cycles: last A/D = ${fmt(st.last.A_D)}, C_lv = ${fmt(st.last.C_lv)}; mean A/D = ${fmt(st.mean.A_D)}, C_lv = ${fmt(st.mean.C_lv)}`
    : `per cycle (Eqs. 1–7): ${st.why || "waiting for steady motion"}`);
  const fe = h.following_error;
  text(document.getElementById("following"), fe
    ? `following error y_cmd − y = ${fmt(fe.now)} m (largest in the window ${fmt(fe.max_abs_window)} m)` : "");
  const tm = h.timing || {};
  text(document.getElementById("timing"), tm.ticks
    ? `loop: ${tm.ticks} ticks, compute p50 ${(tm.compute_p50_s * 1e6).toFixed(1)} µs, p99 ${(tm.compute_p99_s * 1e6).toFixed(1)} µs; lateness p99 ${(tm.lateness_p99_s * 1e6).toFixed(0)} µs, max ${(tm.lateness_max_s * 1e6).toFixed(0)} µs; overruns ${tm.overruns}, missed deadlines ${tm.missed_deadlines}`
    : "loop: no timing yet");
  const emcy = tm.bus_emergencies
    ? `; ${tm.bus_emergencies} emergency message(s), the last ${tm.bus_last_emergency}` : "";
  text(document.getElementById("bus"), tm.bus_frames !== undefined
    ? `EtherCAT: ${tm.bus_frames} frames, ${tm.bus_frames_lost} lost, ${tm.bus_wkc_errors} working-counter errors${emcy}`
    : "");
  const banner = document.getElementById("banner");
  if (h.trips.length) {
    if (banner.hidden) state.bannerDraw = state.draws;
    banner.hidden = false;
    text(banner, h.trips.map(t => `supervisor: ${t.phase} at t = ${t.t.toFixed(3)} s`).join("; "));
  }
  const done = h.verdict ? `; run over: ${h.verdict}${h.reason ? " (" + h.reason + ")" : ""}` : "";
  const drops = h.dropped_samples ? `; ${h.dropped_samples} samples missed by the monitor` : "";
  text(document.getElementById("status"), `t = ${h.t_run.toFixed(2)} s, ${h.samples} samples${done}${drops}`);
  showVerdict(h);
  text(document.getElementById("title"), `vivrig monitor${h.title ? ": " + h.title : ""}`);
  state.drawnAt = performance.now();
  if (typeof h.start_wall === "number" && !h.verdict) {  // display latency: drawn now, made at start + t_run
    state.latency.push(Date.now() / 1000 - (h.start_wall + h.t_run));
    if (state.latency.length > 2000) state.latency.shift();
  }
}

// The end of a run stays on the page: the verdict, why a stop was made and where the record
// is, whatever happens to the connection afterwards.
function showVerdict(h) {
  const el = document.getElementById("verdict");
  if (!h.verdict) { el.hidden = true; return; }
  el.hidden = false;
  el.dataset.verdict = h.verdict;
  const trip = h.trips.length ? `; supervisor: ${h.trips[0].phase} at t = ${h.trips[0].t.toFixed(3)} s` : "";
  text(el, `run over: ${h.verdict}${h.reason ? " (" + h.reason + ")" : ""}${trip}` +
           `${h.record ? "; record: " + h.record : ""}; t = ${h.t_run.toFixed(2)} s, ${h.samples} samples`);
}

function onFrame(buf) {
  const dv = new DataView(buf);
  const n = dv.getUint32(0, true);
  const h = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  const arr = new Float32Array(buf.slice(4 + n));
  const b = h.bins, k = h.channels.length;
  state.centres = arr.subarray(0, b);
  h.channels.forEach((c, i) => {
    state.mins[c] = arr.subarray(b + i * b, b + (i + 1) * b);
    state.maxs[c] = arr.subarray(b + k * b + i * b, b + k * b + (i + 1) * b);
  });
  state.header = h;
  state.frames += 1;
  state.runTimes.push(h.t_run);
  if (state.runTimes.length > 20000) state.runTimes.shift();
  if (h.trips.length && state.tripFrame === null) {
    state.tripFrame = state.frames;
    state.tripDraw = state.draws;
  }
  requestAnimationFrame(draw);
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/ws`);
  ws.binaryType = "arraybuffer";
  ws.onopen = () => { state.connected = true; text(document.getElementById("link"), ""); ws.send(JSON.stringify({ window: state.window, bins: 600 })); };
  ws.onmessage = ev => {
    if (typeof ev.data === "string") {
      const hello = JSON.parse(ev.data);
      state.allowStop = !!hello.allow_stop;
      document.getElementById("control").hidden = !state.allowStop;
      return;
    }
    onFrame(ev.data);
  };
  ws.onclose = () => {
    state.connected = false;
    // after the end the server may go: the verdict stays, and only the link line says so
    const over = state.header && state.header.verdict;
    text(document.getElementById("link"), over ? "the monitor has stopped serving; the page keeps the run's end"
                                                : "connection lost: reconnecting…");
    setTimeout(connect, over ? 5000 : 1000);
  };
  state.ws = ws;
}

for (const b of document.querySelectorAll("#windows button")) {
  b.addEventListener("click", () => {
    state.window = Number(b.dataset.window);
    if (state.ws && state.ws.readyState === 1) state.ws.send(JSON.stringify({ window: state.window }));
  });
}
const params = new URLSearchParams(location.search);
if (params.get("token")) document.getElementById("token").value = params.get("token");
document.getElementById("stop").addEventListener("click", async () => {
  const r = await fetch("/stop", { method: "POST", headers: { "X-Vivrig-Token": document.getElementById("token").value } });
  text(document.getElementById("stop-result"), r.ok ? "stop requested" : `refused: ${await r.text()}`);
});
connect();
