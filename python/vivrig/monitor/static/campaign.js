// vivrig campaign page: polls /campaign.json each second; every value goes in as text.
"use strict";
const view = { polls: 0, status: null };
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
    document.getElementById("status").textContent = st.left + st.running ? "running" : "finished";
  } catch (e) {
    document.getElementById("status").textContent = "cannot read the campaign: retrying";
  }
  setTimeout(poll, 1000);
}
poll();
