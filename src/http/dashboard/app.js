// gyrocast dashboard: a fleet table, a page per gyro and a page per run,
// built from the JSON and SVG routes of the same server. The API key (if
// the server wants one) is asked for once and kept in sessionStorage; it
// travels only in the Authorization header, never in a URL.
"use strict";

const KEY = "gyrocast-key";
const main = document.getElementById("main");

function el(tag, attrs, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (k === "text") e.textContent = v; else e.setAttribute(k, v);
  }
  for (const c of children) e.append(c);
  return e;
}

// One prompt at a time: requests refused together wait for the same key.
let pendingKey = null;
function askKey() {
  if (pendingKey) return pendingKey;
  pendingKey = new Promise((resolve) => {
    const dialog = document.getElementById("keydialog");
    const form = document.getElementById("keyform");
    form.onsubmit = () => {
      sessionStorage.setItem(KEY, document.getElementById("keyinput").value.trim());
      pendingKey = null;
      resolve();
    };
    dialog.showModal();
  });
  return pendingKey;
}

async function api(path, accept) {
  for (let attempt = 0; attempt < 3; attempt++) {
    const headers = { Accept: accept || "application/json" };
    const key = sessionStorage.getItem(KEY);
    if (key) headers.Authorization = "Bearer " + key;
    const resp = await fetch(path, { headers });
    if (resp.status === 401) {
      sessionStorage.removeItem(KEY);
      await askKey();
      continue;
    }
    if (!resp.ok) {
      let detail = resp.statusText;
      try { detail = (await resp.json()).detail || detail; } catch (_) { /* not JSON */ }
      throw new Error(`${resp.status}: ${detail}`);
    }
    return accept && accept.startsWith("image/") ? resp.text() : resp.json();
  }
  throw new Error("no valid API key");
}

// "3 runs", "1 run".
function plural(count, noun) {
  return `${count} ${noun}${count === 1 ? "" : "s"}`;
}

// An RFC 3339 time as "2026-12-16 04:27 UTC"; "–" for none.
function utc(t) {
  if (!t) return "–";
  const d = new Date(t);
  if (Number.isNaN(d.getTime())) return String(t);
  return d.toISOString().slice(0, 16).replace("T", " ") + " UTC";
}

function num(v, digits) {
  if (v === null || v === undefined || Number.isNaN(v)) return "-";
  return Number(v).toPrecision(digits || 4);
}

async function chart(path, label) {
  const box = el("figure", { class: "chart", "data-chart": label });
  box.append(el("figcaption", { class: "muted", text: label }));
  try {
    const svg = await api(path, "image/svg+xml");
    const holder = el("div");
    // The server escapes every text it puts in its SVG.
    holder.innerHTML = svg;
    box.append(holder);
  } catch (e) {
    box.append(el("p", { class: "muted", text: e.message }));
  }
  return box;
}

// ---------------------------------------------------------------- fleet
const fleetState = { coef: "N", horizon: 30, threshold: "", model: "auto", filter: "", sort: "risk", desc: true };

async function fleetPage() {
  const s = fleetState;
  const q = new URLSearchParams({ coef: s.coef, horizon: String(s.horizon), model: s.model });
  if (s.threshold !== "") q.set("threshold", s.threshold);
  const [fleet, gyros] = await Promise.all([api("/v1/fleet?" + q), api("/v1/gyros")]);
  const details = {};
  await Promise.all(gyros.gyros.map(async (g) => {
    details[g.serial] = await api("/v1/gyros/" + encodeURIComponent(g.serial));
  }));
  const unit = fleet.unit;
  const rows = fleet.rows.map((r) => {
    const d = details[r.serial];
    const ax = d ? d.axes.find((a) => a.axis === r.axis) : undefined;
    return {
      serial: r.serial, axis: r.axis,
      last_run: d ? d.last_run_started_at : null,
      n: ax ? ax.coefficients.N : null, b: ax ? ax.coefficients.B : null,
      latest: r.latest, forecast: r.forecast_at_horizon, grade: r.grade,
      over: r.first_step_over_threshold, risk: r.risk, p: r.p_exceed,
      chosen: r.chosen_model,
    };
  });
  // The ranked coefficient has its own column: N or B is not shown twice.
  const columns = [
    ["serial", "serial", true], ["axis", "axis", true], ["last_run", "last run", true],
    ...[["n", "N", "N (deg/√h)"], ["b", "B", "B (deg/h)"]]
      .filter(([, c]) => c !== fleet.coefficient).map(([k, , label]) => [k, label]),
    ["latest", `latest ${fleet.coefficient} (${unit})`],
    ["forecast", `${fleet.coefficient} at +${fleet.horizon} frames (${unit})`], ["grade", "grade"],
    ["over", "first frame over threshold"], ["p", "P(over threshold)"], ["risk", "risk"],
    ["chosen", "model", true],
  ];
  function render() {
    const shown = rows
      .filter((r) => r.serial.toLowerCase().includes(s.filter.toLowerCase()))
      .sort((a, b) => {
        const x = a[s.sort], y = b[s.sort];
        const c = (x === null) - (y === null) || (x < y ? -1 : x > y ? 1 : 0);
        return s.desc ? -c : c;
      });
    const head = el("tr", {}, ...columns.map(([k, label, text]) => {
      const th = el("th", { text: label, "data-key": k });
      if (text) th.classList.add("text");
      if (k === s.sort) th.setAttribute("aria-sort", s.desc ? "descending" : "ascending");
      th.onclick = () => { s.desc = s.sort === k ? !s.desc : true; s.sort = k; render(); };
      return th;
    }));
    const body = shown.map((r) => el("tr", { "data-serial": r.serial },
      el("td", {}, el("a", { href: "#/gyro/" + encodeURIComponent(r.serial), text: r.serial })),
      el("td", { class: "text", text: r.axis }),
      el("td", { class: "text", text: utc(r.last_run) }),
      ...columns.filter(([k]) => k === "n" || k === "b").map(([k]) => el("td", { text: num(r[k]) })),
      el("td", { text: num(r.latest) }),
      el("td", { text: num(r.forecast) }), el("td", { text: r.grade === null ? "-" : String(r.grade) }),
      el("td", { class: r.over ? "over" : "", text: r.over ? "+" + r.over : "–" }),
      el("td", { text: r.p === null || r.p === undefined ? "–" : Math.round(100 * r.p) + " %" }),
      el("td", { text: num(r.risk, 3) }),
      el("td", { class: "text", text: r.chosen || "–" })));
    const table = el("table", { id: "fleet" }, el("thead", {}, head), el("tbody", {}, ...body));
    document.getElementById("fleet-holder").replaceChildren(table);
  }
  const input = (label, value, onchange, attrs) => {
    const i = el("input", Object.assign({ value }, attrs || {}));
    i.onchange = () => { onchange(i.value); fleetPage().catch(fail); };
    return el("label", {}, label, i);
  };
  const select = (label, value, options, onchange) => {
    const sel = el("select", {}, ...options.map((o) => el("option", { value: o, text: o })));
    sel.value = value;
    sel.onchange = () => { onchange(sel.value); fleetPage().catch(fail); };
    return el("label", {}, label, sel);
  };
  const filter = el("input", { value: s.filter, placeholder: "serial contains…", id: "filter" });
  filter.oninput = () => { s.filter = filter.value; render(); };
  main.replaceChildren(
    el("h1", { text: "Fleet" }),
    el("div", { class: "controls" },
      select("coefficient", s.coef, ["N", "B", "K", "Q", "R"], (v) => { s.coef = v; }),
      select("model", s.model, ["auto", "classic", "improved"], (v) => { s.model = v; }),
      input("horizon (frames)", String(s.horizon), (v) => { s.horizon = v; }, { type: "number", min: "1", max: "120" }),
      input(`threshold (${unit})`, s.threshold, (v) => { s.threshold = v; }, { type: "number", step: "any" }),
      el("label", {}, "filter", filter)),
    el("div", { id: "fleet-holder" }),
    el("p", { class: "muted", text: `${rows.length} rows (gyro × axis). P = probability of exceeding the threshold within the horizon. Risk = forecast at the horizon ÷ threshold (÷ latest without one). Model = the one that made the forecast (auto's choice). Click a heading to sort.` }));
  render();
}

// ----------------------------------------------------------------- gyro
// The fewest points a grey model forecasts from (grey::gm11::MIN_POINTS).
const MIN_FORECAST_POINTS = 4;

async function gyroPage(serial) {
  const s = encodeURIComponent(serial);
  const [g, jobs] = await Promise.all([api("/v1/gyros/" + s), api("/v1/jobs?limit=200&serial=" + s)]);
  const runs = [...new Map(jobs.jobs.map((j) => [j.run_id, j])).values()];
  const coefs = el("table", {},
    el("thead", {}, el("tr", {}, ...["axis", "latest frame", "Q (arcsec)", "N (deg/√h)", "B (deg/h)", "K (deg/h/√h)", "R (deg/h²)"]
      .map((h, i) => el("th", { class: i < 2 ? "text" : "", text: h })))),
    el("tbody", {}, ...g.axes.map((a) => el("tr", {},
      el("td", { text: a.axis }), el("td", { class: "text", text: utc(a.t) }),
      ...["Q", "N", "B", "K", "R"].map((c) => el("td", { text: num(a.coefficients[c]) }))))));
  const runList = el("ul", {}, ...runs.map((j) => el("li", {},
    el("a", { href: "#/run/" + j.run_id, text: "run " + j.run_id }), ` — job ${j.id} ${j.status}`)));
  const charts = el("div", { class: "charts" });
  main.replaceChildren(el("h1", { text: "Gyro " + serial }),
    el("p", { class: "muted", text: `${plural(g.runs, "run")}; last started ${utc(g.last_run_started_at)}` }),
    coefs, el("h2", { text: "Runs" }), runList, el("h2", { text: "Histories and forecasts" }), charts);
  for (const a of g.axes) {
    for (const c of ["N", "B"]) {
      const label = `${c}, axis ${a.axis}: history, fit and forecast with its 80 % interval`;
      // A term no frame resolves has no history to forecast: say so rather
      // than ask for a forecast the server must refuse.
      const h = await api(`/v1/gyros/${s}/coefficients?` + new URLSearchParams({ axis: a.axis, coef: c }));
      if (h.points.length < MIN_FORECAST_POINTS) {
        const box = el("figure", { class: "chart", "data-chart": label });
        box.append(el("figcaption", { class: "muted", text: label }),
          el("p", { class: "muted", text: `${c} is resolved in ${plural(h.points.length, "frame")}; a forecast needs ${MIN_FORECAST_POINTS} (the run pages say why).` }));
        charts.append(box);
        continue;
      }
      // The model the history supports best (auto), with its 80 %
      // interval, and the fleet table's threshold line when it is about c.
      const q = new URLSearchParams({ axis: a.axis, coef: c, model: "auto", horizon: "30" });
      if (fleetState.threshold !== "" && fleetState.coef === c) q.set("threshold", fleetState.threshold);
      charts.append(await chart(`/v1/gyros/${s}/forecast.svg?` + q, label));
    }
  }
}

// ------------------------------------------------------------------ run
async function runPage(id) {
  const run = await api("/v1/runs/" + encodeURIComponent(id));
  const charts = el("div", { class: "charts" });
  main.replaceChildren(el("h1", { text: `Run ${run.id} of ` }, el("a", { href: "#/gyro/" + encodeURIComponent(run.serial), text: run.serial })),
    el("p", { class: "muted", text: `${run.n_samples} samples at ${run.sample_rate_hz} Hz from ${utc(run.started_at)}, axes ${run.axes.join(", ")}, frames of ${run.frame_s} s; job ${run.job ? run.job.status : "–"}` }),
    charts);
  for (const axis of run.axes) {
    const q = new URLSearchParams({ axis });
    charts.append(await chart(`/v1/runs/${run.id}/allan.svg?` + q, `Allan deviation, axis ${axis}`));
  }
  for (const c of ["N", "B"]) {
    charts.append(await chart(`/v1/runs/${run.id}/frames.svg?coef=${c}`, `${c} per frame`));
  }
}

// --------------------------------------------------------------- router
function fail(e) {
  main.replaceChildren(el("p", { class: "error", text: "Could not load: " + e.message }));
}

async function route() {
  const hash = decodeURIComponent(location.hash.slice(1) || "/");
  const parts = hash.split("/").filter(Boolean);
  document.body.dataset.page = parts[0] || "fleet";
  try {
    if (parts[0] === "gyro" && parts[1]) await gyroPage(parts[1]);
    else if (parts[0] === "run" && parts[1]) await runPage(parts[1]);
    else await fleetPage();
    document.body.dataset.ready = "yes";
  } catch (e) {
    fail(e);
  }
}

window.addEventListener("hashchange", () => { document.body.dataset.ready = "no"; route(); });
route();
