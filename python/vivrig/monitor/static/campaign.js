// vivrig campaign page: polls /campaign.json each second; every value goes in as text.
"use strict";
const view = { polls: 0, status: null, mapDraws: 0, mapRuns: 0 };
window.vivrig = view;
function cell(tr, s) { const td = document.createElement("td"); td.textContent = s; tr.appendChild(td); return td; }
function num(x) { return x === null || x === undefined ? "—" : x.toPrecision(4); }
function hms(s) { if (s === null || s === undefined) return "—"; s = Math.round(s); return `${Math.floor(s / 60)} min ${s % 60} s`; }
async function poll() {
  try {
    const r = await fetch("/campaign.json");
    const st = await r.json();
    view.status = st; view.polls += 1;
    for (const k of ["done", "failed", "running", "left", "total"]) document.getElementById(k).textContent = String(st[k]);
    document.getElementById("eta").textContent = hms(st.eta_s);
    document.getElementById("title").textContent = `vivrig campaign: ${st.folder}`;
    const body = document.querySelector("#runs tbody");
    body.replaceChildren(...st.runs.map(run => {
      const tr = document.createElement("tr");
      tr.dataset.hash = run.hash; tr.dataset.state = run.state;
      cell(tr, run.name); cell(tr, run.state); cell(tr, run.status);
      cell(tr, num(run.A_D)); cell(tr, num(run.C_lv)); cell(tr, run.reason || "");
      const td = cell(tr, "");
      if (run.record) {
        const a = document.createElement("a");
        a.href = "/records/" + encodeURIComponent(run.record.split("/").pop());
        a.textContent = "record";
        td.appendChild(a);
      }
      return tr;
    }));
    if (st.adaptive) drawAdaptive(st.adaptive);
    document.getElementById("status").textContent = st.left + st.running ? "running" : "finished";
  } catch (e) {
    document.getElementById("status").textContent = "cannot read the campaign: retrying";
  }
  setTimeout(poll, 1000);
}
// An adaptive campaign's map (map.json, rewritten after every round): the posterior mean and σ
// of the learned quantity over the first two parameters as heat maps (or, for one parameter,
// the mean with its 95 % band), the runs numbered in the order taken.
const VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
function colour(t) {
  t = Math.min(1, Math.max(0, t)) * (VIRIDIS.length - 1);
  const i = Math.min(VIRIDIS.length - 2, Math.floor(t)), f = t - i;
  return VIRIDIS[i].map((c, k) => Math.round(c + f * (VIRIDIS[i + 1][k] - c)));
}
const PAD = { l: 48, r: 12, t: 10, b: 34 };
function frame(ctx, w, h, xr, yr, xname, yname) {
  ctx.fillStyle = "#222"; ctx.font = "11px sans-serif"; ctx.textAlign = "center";
  for (let k = 0; k <= 4; k++) {
    const x = PAD.l + (w - PAD.l - PAD.r) * k / 4, y = h - PAD.b + 14;
    ctx.fillText((xr[0] + (xr[1] - xr[0]) * k / 4).toPrecision(3), x, y);
  }
  ctx.fillText(xname, PAD.l + (w - PAD.l - PAD.r) / 2, h - 4);
  ctx.textAlign = "right";
  for (let k = 0; k <= 4; k++) {
    const y = h - PAD.b - (h - PAD.t - PAD.b) * k / 4;
    ctx.fillText((yr[0] + (yr[1] - yr[0]) * k / 4).toPrecision(3), PAD.l - 4, y + 4);
  }
  ctx.save(); ctx.translate(10, (h - PAD.b) / 2); ctx.rotate(-Math.PI / 2); ctx.textAlign = "center";
  ctx.fillText(yname, 0, 0); ctx.restore();
}
function heat(id, axes, field, names, runs, level, contour) {
  const c = document.getElementById(id), ctx = c.getContext("2d"), w = c.width, h = c.height;
  ctx.clearRect(0, 0, w, h);
  const flat = field.flat(), lo = Math.min(...flat), hi = Math.max(...flat), span = hi - lo || 1;
  const nx = axes[0].length, ny = axes[1].length, pw = (w - PAD.l - PAD.r) / nx, ph = (h - PAD.t - PAD.b) / ny;
  for (let i = 0; i < nx; i++) for (let j = 0; j < ny; j++) {
    const [r, g, b] = colour((field[i][j] - lo) / span);
    ctx.fillStyle = `rgb(${r},${g},${b})`;
    ctx.fillRect(PAD.l + i * pw, h - PAD.b - (j + 1) * ph, pw + 0.5, ph + 0.5);
  }
  if (contour) {  // cells where the mean changes sign against the level, outlined
    ctx.fillStyle = "#e8303a";
    for (let i = 0; i + 1 < nx; i++) for (let j = 0; j + 1 < ny; j++) {
      const s = Math.sign(field[i][j] - level);
      if (s !== Math.sign(field[i + 1][j] - level) || s !== Math.sign(field[i][j + 1] - level))
        ctx.fillRect(PAD.l + (i + 0.5) * pw, h - PAD.b - (j + 1.5) * ph, Math.max(pw, 2), Math.max(ph, 2));
    }
  }
  const xr = [axes[0][0], axes[0][nx - 1]], yr = [axes[1][0], axes[1][ny - 1]];
  ctx.font = "10px sans-serif"; ctx.textAlign = "left";
  for (const run of runs) {
    const px = PAD.l + (run.point[names[0]] - xr[0]) / (xr[1] - xr[0]) * (w - PAD.l - PAD.r);
    const py = h - PAD.b - (run.point[names[1]] - yr[0]) / (yr[1] - yr[0]) * (h - PAD.t - PAD.b);
    ctx.fillStyle = run.value === null ? "#e8303a" : "#fff";
    ctx.beginPath(); ctx.arc(px, py, 3, 0, 2 * Math.PI); ctx.fill();
    ctx.fillText(String(run.order), px + 4, py - 3);
  }
  frame(ctx, w, h, xr, yr, names[0], names[1]);
  return [lo, hi];
}
function band(id, axis, mean, std, name, learn, runs, which) {
  const c = document.getElementById(id), ctx = c.getContext("2d"), w = c.width, h = c.height;
  ctx.clearRect(0, 0, w, h);
  const ys = which === "mean" ? mean.map((m, i) => [m - 1.96 * std[i], m + 1.96 * std[i]]).flat() : std;
  const vals = runs.filter(r => r.value !== null).map(r => r.value);
  const all = which === "mean" ? ys.concat(vals) : ys;
  const lo = Math.min(...all), hi = Math.max(...all), span = hi - lo || 1;
  const xr = [axis[0], axis[axis.length - 1]];
  const X = x => PAD.l + (x - xr[0]) / (xr[1] - xr[0]) * (w - PAD.l - PAD.r);
  const Y = y => h - PAD.b - (y - lo) / span * (h - PAD.t - PAD.b);
  ctx.strokeStyle = "#3b528b"; ctx.lineWidth = 2; ctx.beginPath();
  (which === "mean" ? mean : std).forEach((m, i) => (i ? ctx.lineTo(X(axis[i]), Y(m)) : ctx.moveTo(X(axis[i]), Y(m))));
  ctx.stroke();
  if (which === "mean") {
    ctx.fillStyle = "#222";
    for (const r of runs) if (r.value !== null) { ctx.beginPath(); ctx.arc(X(r.point[name]), Y(r.value), 3, 0, 2 * Math.PI); ctx.fill(); }
  }
  frame(ctx, w, h, xr, [lo, hi], name, which === "mean" ? learn : `σ of ${learn}`);
  return [lo, hi];
}
function drawAdaptive(a) {
  document.getElementById("adaptive").hidden = false;
  const acc = a.accuracy.length ? a.accuracy[a.accuracy.length - 1] : null;
  document.getElementById("map-title").textContent = `adaptive ${a.goal} of ${a.learn}: ${a.runs.length} runs of ${a.budget}`;
  document.getElementById("accuracy").textContent =
    (acc ? `accuracy after ${acc[0]} runs: ${acc[1].toPrecision(3)}` : "accuracy: after the first round") +
    (a.stopped ? ` · stopped: ${a.stopped}` : "");
  if (!a.mean) return;
  if (a.names.length === 2) {
    const [lo, hi] = heat("map-mean", a.axes, a.mean, a.names, a.runs, a.level, a.goal === "contour");
    document.getElementById("cap-mean").textContent = `posterior mean of ${a.learn}: ${lo.toPrecision(3)} (dark) to ${hi.toPrecision(3)} (light)` + (a.goal === "contour" ? `; red: ${a.learn} = ${a.level}` : "");
    const [slo, shi] = heat("map-std", a.axes, a.std, a.names, a.runs, 0, false);
    document.getElementById("cap-std").textContent = `σ of ${a.learn}: ${slo.toPrecision(3)} to ${shi.toPrecision(3)}`;
  } else {
    band("map-mean", a.axes[0], a.mean, a.std, a.names[0], a.learn, a.runs, "mean");
    band("map-std", a.axes[0], a.mean, a.std, a.names[0], a.learn, a.runs, "std");
    document.getElementById("cap-mean").textContent = `posterior mean of ${a.learn} with its 95 % band; dots: the runs`;
  }
  view.mapDraws += 1; view.mapRuns = a.runs.length;
}
poll();
