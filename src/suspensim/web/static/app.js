// suspensim page: build the form from /api/config, run jobs, draw the results.
"use strict";

const COLORS = { passive: "#6b6b6b", lqr: "#1f63b4", fslqr: "#c62828", pid: "#2e7d32" };
const PALETTE = ["#8e44ad", "#e67e22", "#00838f", "#6d4c41", "#ad1457"];
const PAPER_SET = ["passive", "lqr", "fslqr", "pid"];
const METRICS = [
  { key: "swsc", label: "SWSc", unit: "–", title: "Suspension work stroke coefficient SWSc", axis: "SWSc (–)" },
  { key: "dtlc", label: "DTLc", unit: "–", title: "Dynamic tyre load coefficient DTLc", axis: "DTLc (–)" },
  { key: "acc", label: "acceleration", unit: "m/s²", title: "Sprung-mass acceleration", axis: "acceleration (m/s²)" },
  { key: "force", label: "force", unit: "N", title: "Actuator force", axis: "force (N)" },
];
const FIELDS = {
  "vehicle-fields": [
    ["ms", "sprung mass m_s", "kg"], ["mu", "unsprung mass m_u", "kg"],
    ["ks", "suspension stiffness k_s", "N/m"], ["cs", "suspension damping c_s", "N·s/m"],
    ["kt", "tyre stiffness k_t", "N/m"], ["ct", "tyre damping c_t", "N·s/m"],
    ["z_max", "travel limit z_max", "m"],
  ],
  "range-fields": [
    ["ms_range", "m_s low", "kg", 0], ["ms_range", "m_s high", "kg", 1],
    ["mu_range", "m_u low", "kg", 0], ["mu_range", "m_u high", "kg", 1],
  ],
  "noise-fields": [["travel_noise", "travel sensor RMS", "m"], ["acc_noise", "accelerometer RMS", "m/s²"],
                   ["sensor_bandwidth_hz", "sensor bandwidth", "Hz"]],
  "road-fields": [
    ["speed_kmh", "speed V", "km/h"], ["bump_height", "bump height A_b", "m", undefined, "bump-only"],
    ["bump_length", "bump length L", "m", undefined, "bump-only"],
  ],
  "run-fields": [
    ["duration", "duration", "s"], ["warmup", "warm-up", "s"], ["dt", "time step dt", "s"],
    ["samples", "samples (cars)", "–"], ["seed", "seed", "–"],
  ],
};
const PARAMS = {
  lqr: { field: "weights", labels: ["q1 (SWSc)", "q2 (DTLc)", "q3 (acc.)", "q4 (force)"], unit: "–", title: "LQR weights" },
  fslqr: { field: "weights", labels: ["q1 (SWSc)", "q2 (DTLc)", "q3 (acc.)", "q4 (force)"], unit: "–", title: "FSLQR weights" },
  pid: { field: "gains", labels: ["Kp", "Ki", "Kd"], unit: "N·s/m", title: "PID gains (on the body acceleration)" },
};

const state = { config: null, job: null, timer: null, result: null, request: null, durationEdited: false };
const $ = (id) => document.getElementById(id);

function fieldId(name, index, controller) {
  return ["f", controller, name, index].filter((p) => p !== undefined && p !== null).join("-");
}

function addField(grid, name, label, unit, index, cls, controller, value) {
  const id = fieldId(name, index, controller);
  const lab = document.createElement("label");
  lab.htmlFor = id; lab.textContent = label;
  const input = document.createElement("input");
  Object.assign(input, { id, type: "text", inputMode: "decimal", spellcheck: false });
  input.dataset.field = name;
  if (index !== undefined) input.dataset.index = index;
  if (controller) input.dataset.controller = controller;
  input.value = value === undefined || value === null ? "" : String(value);
  input.setAttribute("aria-describedby", `err-${id}`);
  const u = document.createElement("span");
  u.className = "unit"; u.textContent = unit;
  const err = document.createElement("div");
  err.className = "error"; err.id = `err-${id}`; err.setAttribute("role", "alert");
  for (const node of [lab, input, u, err]) { if (cls) node.classList.add(cls); grid.appendChild(node); }
  input.addEventListener("input", () => { showError(input, ""); if (name === "duration") state.durationEdited = true; });
  return input;
}

function controllerColor(name, i) { return COLORS[name] || PALETTE[i % PALETTE.length]; }

function buildForm(cfg) {
  const d = cfg.defaults;
  for (const [gridId, list] of Object.entries(FIELDS)) {
    const grid = $(gridId);
    for (const [name, label, unit, index, cls] of list) {
      let value = index === undefined ? d[name] : d[name][index];
      if (name === "duration") value = d.duration.bump;
      addField(grid, name, label, unit, index, cls, undefined, value);
    }
  }
  $("f-road").value = "bump";
  for (const c of Object.keys(cfg.road_classes)) {
    const opt = document.createElement("option");
    opt.value = c; opt.textContent = `${c}  (Gq(n0) = ${(cfg.road_classes[c] * 1e6).toPrecision(3)}·10⁻⁶ m³)`;
    $("f-road_class").appendChild(opt);
  }
  $("f-road_class").value = d.road_class;
  const list = $("controller-list"), params = $("controller-params");
  cfg.controllers.forEach((name, i) => {
    const lab = document.createElement("label");
    lab.className = "check controller";
    lab.innerHTML = `<input type="checkbox" id="c-${name}" value="${name}"> <span class="swatch" style="background:${controllerColor(name, i)}"></span>${name}`;
    list.appendChild(lab);
    const tick = lab.querySelector("input");
    tick.checked = PAPER_SET.includes(name);
    const p = PARAMS[name];
    if (!p) return;
    const box = document.createElement("div");
    box.className = "param-box"; box.id = `params-${name}`;
    const dim = () => box.classList.toggle("unused", !tick.checked);
    tick.addEventListener("change", dim);
    dim();
    const head = document.createElement("div");
    head.className = "param-title"; head.textContent = p.title;
    box.appendChild(head);
    const grid = document.createElement("div");
    grid.className = "grid";
    const values = p.field === "weights" ? d.weights[name] : d.gains[name];
    p.labels.forEach((label, j) => addField(grid, p.field, label, p.unit, j, null, name, values[j]));
    box.appendChild(grid);
    const buttons = document.createElement("div");
    buttons.className = "actions";
    if (name === "fslqr") buttons.appendChild(button("optimise-fslqr", "Optimise FSLQR weights", optimiseFslqr));
    if (name === "lqr") buttons.appendChild(button("design-lqr", "Show LQR gain", designLqr));
    if (buttons.children.length) box.appendChild(buttons);
    params.appendChild(box);
  });
  $("f-road").addEventListener("change", updateRoad);
  $("f-uncertainty").addEventListener("change", updateToggles);
  $("f-noise").addEventListener("change", updateToggles);
  updateRoad();
  updateToggles();
}

function button(id, text, handler) {
  const b = document.createElement("button");
  Object.assign(b, { type: "button", id, textContent: text });
  b.addEventListener("click", handler);
  return b;
}

function updateRoad() {
  const bump = $("f-road").value === "bump";
  document.querySelectorAll(".bump-only").forEach((n) => { n.hidden = !bump; });
  document.querySelectorAll(".random-only").forEach((n) => { n.hidden = bump; });
  if (!state.durationEdited) $("f-duration").value = state.config.defaults.duration[bump ? "bump" : "random"];
}

function updateToggles() {
  document.querySelectorAll("#range-fields input").forEach((n) => { n.disabled = !$("f-uncertainty").checked; });
  document.querySelectorAll("#noise-fields input").forEach((n) => { n.disabled = !$("f-noise").checked; });
}

// ---- validation --------------------------------------------------------------------

function showError(input, message) {
  const err = $(`err-${input.id}`);
  if (err) err.textContent = message;
  input.classList.toggle("invalid", Boolean(message));
  input.setAttribute("aria-invalid", message ? "true" : "false");
}

function checkNumber(input) {
  const text = input.value.trim();
  const lim = state.config.fields[input.dataset.field] || {};
  const v = Number(text);
  let msg = "";
  if (text === "") msg = "required";
  else if (!Number.isFinite(v)) msg = `not a number: "${text}"`;
  else if (lim.type === "integer" && !Number.isInteger(v)) msg = "must be a whole number";
  else if (lim.exclusiveMinimum !== undefined && !(v > lim.exclusiveMinimum)) msg = `must be > ${lim.exclusiveMinimum}`;
  else if (lim.minimum !== undefined && v < lim.minimum) msg = `must be ≥ ${lim.minimum}`;
  else if (lim.maximum !== undefined && v > lim.maximum) msg = `must be ≤ ${lim.maximum}`;
  else if (lim.exclusiveMaximum !== undefined && !(v < lim.exclusiveMaximum)) msg = `must be < ${lim.exclusiveMaximum}`;
  showError(input, msg);
  return msg ? null : v;
}

function readInputs(inputs) {
  let ok = true;
  const values = inputs.map((input) => { const v = checkNumber(input); if (v === null) ok = false; return v; });
  return ok ? values : null;
}

function value(name) { return readInputs([$(fieldId(name))]); }

function clearErrors() {
  document.querySelectorAll(".error").forEach((n) => { n.textContent = ""; });
  document.querySelectorAll("input.invalid").forEach((n) => showError(n, ""));
}

function vehicleRequest() {
  const out = {};
  let ok = true;
  for (const [name] of FIELDS["vehicle-fields"]) {
    const v = value(name);
    if (v === null) ok = false; else out[name] = v[0];
  }
  for (const name of ["ms_range", "mu_range"]) {
    const inputs = [0, 1].map((j) => $(fieldId(name, j)));
    if (!$("f-uncertainty").checked) { out[name] = state.config.defaults[name]; continue; }
    const v = readInputs(inputs);
    if (v === null) { ok = false; continue; }
    if (v[0] > v[1]) { showError(inputs[1], "must be ≥ the low end"); ok = false; continue; }
    out[name] = v;
  }
  return ok ? out : null;
}

function buildRequest() {
  clearErrors();
  const vehicle = vehicleRequest();
  let ok = vehicle !== null;
  const req = { ...(vehicle || {}) };
  req.no_uncertainty = !$("f-uncertainty").checked;
  req.no_noise = !$("f-noise").checked;
  for (const name of ["travel_noise", "acc_noise", "sensor_bandwidth_hz"]) {
    const v = req.no_noise ? [state.config.defaults[name]] : value(name);
    if (v === null) ok = false; else req[name] = v[0];
  }
  req.road = $("f-road").value;
  req.road_class = $("f-road_class").value;
  req.start = $("f-start").value;
  const roadFields = ["speed_kmh"].concat(req.road === "bump" ? ["bump_height", "bump_length"] : []);
  for (const name of roadFields.concat(["duration", "warmup", "dt", "samples", "seed"])) {
    const v = value(name);
    if (v === null) ok = false; else req[name] = v[0];
  }
  req.controllers = [];
  for (const name of state.config.controllers) {
    if (!$(`c-${name}`).checked) continue;
    const spec = { controller: name };
    const p = PARAMS[name];
    if (p) {
      const v = readInputs(p.labels.map((_, j) => $(fieldId(p.field, j, name))));
      if (v === null) ok = false; else spec[p.field] = v;
    }
    req.controllers.push(spec);
  }
  if (!req.controllers.length) { $("err-form").textContent = "Tick at least one controller."; ok = false; }
  if (ok && req.samples && req.duration && req.dt) {
    const runs = req.controllers.length + (req.controllers.some((c) => c.controller === "passive") ? 0 : 1);
    const work = runs * (req.samples + (req.samples > 1 ? 1 : 0)) * Math.round((req.duration + req.warmup) / req.dt);
    if (work > state.config.limits.max_work) {
      showError($(fieldId("samples")), `too much work: ${work.toLocaleString("en")} car-steps > ${state.config.limits.max_work.toLocaleString("en")}`);
      ok = false;
    }
  }
  return ok ? req : null;
}

// Put the API's 422 messages beside the fields they name.
function showApiErrors(detail, req) {
  const general = [];
  for (const d of Array.isArray(detail) ? detail : [{ loc: [], msg: String(detail) }]) {
    const loc = (d.loc || []).slice(d.loc && d.loc[0] === "body" ? 1 : 0);
    let input = null;
    if (loc[0] === "controllers" && req && req.controllers && req.controllers[loc[1]]) {
      const name = req.controllers[loc[1]].controller;
      input = $(fieldId(loc[2], loc[3] ?? 0, name)) || $(`c-${name}`);
    } else if (loc.length) {
      input = $(fieldId(loc[0], typeof loc[1] === "number" ? loc[1] : undefined)) || $(fieldId(loc[0], 0));
    }
    if (input && $(`err-${input.id}`)) showError(input, d.msg);
    else general.push(d.msg);
  }
  $("err-form").textContent = general.join("; ") || "The server refused the request: see the marked fields.";
}

// ---- running ---------------------------------------------------------------------

async function api(method, url, body) {
  const res = await fetch(url, { method, headers: body ? { "Content-Type": "application/json" } : {},
                                 body: body ? JSON.stringify(body) : undefined });
  const data = await res.json().catch(() => ({ detail: `HTTP ${res.status}` }));
  return { ok: res.ok, status: res.status, data };
}

function setRunning(running) {
  $("run").disabled = running;
  $("cancel").disabled = !running;
  $("progress").hidden = false;
}

function setProgress(job) {
  const pct = Math.round(100 * job.progress);
  $("progress-bar").setAttribute("aria-valuenow", pct);
  $("progress-bar").firstElementChild.style.width = `${pct}%`;
  const words = { queued: "queued", running: "running", done: "done", cancelled: "cancelled", failed: "failed" };
  $("progress-text").textContent = `${words[job.status]}: ${job.done} / ${job.total} cars (${pct} %)`;
}

async function run(event) {
  if (event) event.preventDefault();
  if (state.job) return;
  const req = buildRequest();
  if (!req) { if (!$("err-form").textContent) $("err-form").textContent = "Fix the marked fields."; return; }
  $("err-form").textContent = "";
  setRunning(true);
  const r = await api("POST", "/api/jobs", req);
  if (!r.ok) { setRunning(false); $("progress").hidden = true; showApiErrors(r.data.detail, req); return; }
  state.job = r.data.id;
  state.request = req;
  setProgress(r.data);
  poll();
}

async function poll() {
  if (!state.job) return;
  const r = await api("GET", `/api/jobs/${state.job}`);
  if (!r.ok) { finish(); $("err-form").textContent = String(r.data.detail); return; }
  setProgress(r.data);
  if (r.data.status === "done") { finish(); render(r.data.result, state.request); }
  else if (r.data.status === "failed") {
    finish();
    showApiErrors([{ loc: r.data.error_loc || [], msg: r.data.error }], state.request);
  }
  else if (r.data.status === "cancelled") { finish(); }
  else state.timer = setTimeout(poll, 200);
}

function finish() {
  clearTimeout(state.timer);
  state.job = null;
  setRunning(false);
}

async function cancel() {
  if (!state.job) return;
  const id = state.job;
  $("progress-text").textContent = "cancelling…";
  await api("DELETE", `/api/jobs/${id}`);
}

// ---- design ----------------------------------------------------------------------

function fmtVec(v) { return `[${v.map((x) => fmt(x)).join(", ")}]`; }

async function optimiseFslqr() {
  clearErrors();
  const vehicle = vehicleRequest();
  if (!vehicle) return;
  const out = $("design-out");
  out.textContent = "optimising the FSLQR weights (eq. 15-18)…";
  $("optimise-fslqr").disabled = true;
  const r = await api("POST", "/api/design/fslqr", vehicle);
  $("optimise-fslqr").disabled = false;
  if (!r.ok) { out.textContent = ""; showApiErrors(r.data.detail, null); return; }
  const d = r.data;
  d.weights.forEach((w, j) => { $(fieldId("weights", j, "fslqr")).value = String(Number(w.toPrecision(6))); });
  out.innerHTML = "";
  out.append(designTable("FSLQR optimum", [
    ["weights q1..q4", fmtVec(d.weights), "–"], ["gain K", fmtVec(d.gain), "N/m, N/m, N·s/m, N·s/m"],
    ["objective |K2| / min(|K1|,|K3|,|K4|)", fmt(d.objective), "–"],
    ["constraint K3 + K4", fmt(d.constraint_residual), "N·s/m"],
    ["feasible starts", `${d.feasible_starts} of ${d.starts}`, ""],
  ], "fslqr-design"));
}

async function designLqr() {
  clearErrors();
  const vehicle = vehicleRequest();
  const weights = readInputs([0, 1, 2, 3].map((j) => $(fieldId("weights", j, "lqr"))));
  if (!vehicle || !weights) return;
  const r = await api("POST", "/api/design/lqr", { ...vehicle, weights });
  const out = $("design-out");
  if (!r.ok) {
    out.textContent = "";
    // the weights of this request are the LQR controller's fields
    const detail = (r.data.detail || []).map((d) => (d.loc[1] === "weights"
      ? { ...d, loc: ["body", "controllers", 0, ...d.loc.slice(1)] } : d));
    showApiErrors(detail, { controllers: [{ controller: "lqr" }] });
    return;
  }
  out.innerHTML = "";
  out.append(designTable("LQR design", [["gain K", fmtVec(r.data.gain), "N/m, N/m, N·s/m, N·s/m"],
    ["poles", r.data.closed_loop_poles.map(poleText).join(", "), "1/s"]], "lqr-design"));
}

function designTable(title, rows, id) {
  const t = document.createElement("table");
  t.className = "kv"; t.id = id;
  t.innerHTML = `<caption>${title}</caption>` + rows.map(([k, v, u]) => `<tr><th>${k}</th><td>${v}</td><td class="unit">${u}</td></tr>`).join("");
  return t;
}

// ---- results ---------------------------------------------------------------------

function fmt(v) {
  if (v === null || v === undefined) return "—";
  const a = Math.abs(v);
  if (a !== 0 && (a >= 1e5 || a < 1e-3)) return v.toExponential(3);
  return Number(v.toPrecision(4)).toString();
}

function poleText([re, im]) {
  return im === 0 ? fmt(re) : `${fmt(re)} ${im < 0 ? "−" : "+"} ${fmt(Math.abs(im))}j`;
}

function cell(value, name, key, digits) {
  const td = document.createElement("td");
  td.textContent = digits === undefined ? fmt(value) : (value === null ? "—" : value.toFixed(digits));
  td.dataset.controller = name; td.dataset.key = key;
  td.dataset.value = value === null ? "" : String(value);
  return td;
}

function headerRow(table, labels) {
  const tr = document.createElement("tr");
  for (const label of labels) { const th = document.createElement("th"); th.innerHTML = label; tr.appendChild(th); }
  table.createTHead().appendChild(tr);
}

// How far each Monte Carlo RMS is from the exact one (random road, linear stable loop).
function renderExact(result, names) {
  const have = names.filter((n) => result.results[n].exact_rms);
  $("exact-box").hidden = !have.length;
  const t = $("exact-table");
  t.replaceChildren();
  if (!have.length) return;
  const keys = METRICS.filter((m) => m.key !== "force");
  headerRow(t, ["controller"].concat(keys.map((m) => `${m.label} exact<br><span class="unit">${m.unit}</span>`),
    keys.map((m) => `${m.label} MC − exact<br><span class="unit">%</span>`)));
  const body = t.createTBody();
  for (const n of have) {
    const r = result.results[n];
    const tr = body.insertRow();
    const th = document.createElement("th"); th.textContent = n; tr.appendChild(th);
    for (const m of keys) tr.appendChild(cell(r.exact_rms[m.key], n, `exact.${m.key}`));
    for (const m of keys) tr.appendChild(cell(100 * r.relative_error[m.key], n, `error.${m.key}`, 1));
  }
}

function render(result, req) {
  state.result = result;
  const names = Object.keys(result.results);
  const first = result.results[names[0]];
  const where = req.road === "bump" ? `bump A_b = ${req.bump_height} m, L = ${req.bump_length} m`
                                    : `ISO 8608 class ${req.road_class}`;
  $("summary").textContent = `${where} at ${req.speed_kmh} km/h · ${first.duration} s at dt = ${first.dt} s · ` +
    `${req.samples} car(s), seed ${req.seed}${req.no_uncertainty ? ", nominal masses" : ""}${req.road === "random" ? ` · cars start ${first.start === "stationary" ? "stationary" : "at rest"}` : ""} · sensor noise ${req.no_noise ? "off" : "on"} · plots: first sampled car` +
    (result.passive_baseline_added ? " · passive added as the baseline" : "");
  METRICS.forEach((m) => {
    SuspPlot.lineChart($(`chart-${m.key}`), {
      title: m.title, xLabel: "time (s)", yLabel: m.axis,
      series: names.filter((n) => result.results[n].series).map((n, i) => ({
        name: n, color: controllerColor(n, state.config.controllers.indexOf(n) >= 0 ? state.config.controllers.indexOf(n) : i),
        x: result.results[n].time, y: result.results[n].series[m.key] })),
    });
  });
  const rms = $("rms-table");
  rms.replaceChildren();
  headerRow(rms, ["controller"].concat(METRICS.map((m) => `${m.label} RMS<br><span class="unit">${m.unit}</span>`),
    ["SWSc peak<br><span class=unit>–</span>", "DTLc peak<br><span class=unit>–</span>", "limits<br><span class=unit>SWSc, DTLc &lt; 1</span>", "diverged<br><span class=unit>cars</span>"]));
  const body = rms.createTBody();
  for (const n of names) {
    const r = result.results[n];
    const tr = body.insertRow();
    const th = document.createElement("th"); th.textContent = n; tr.appendChild(th);
    for (const m of METRICS) tr.appendChild(cell(r.rms[m.key], n, `rms.${m.key}`));
    tr.appendChild(cell(r.peak.swsc, n, "peak.swsc"));
    tr.appendChild(cell(r.peak.dtlc, n, "peak.dtlc"));
    const lim = document.createElement("td"); lim.textContent = r.within_limits ? "yes" : "NO";
    lim.className = r.within_limits ? "ok" : "bad"; tr.appendChild(lim);
    const dv = document.createElement("td"); dv.textContent = r.diverged; tr.appendChild(dv);
  }
  renderExact(result, names);
  const imp = $("improvement-table");
  imp.replaceChildren();
  headerRow(imp, ["controller", "SWSc", "DTLc", "acceleration"]);
  const ib = imp.createTBody();
  for (const n of names) {
    const tr = ib.insertRow();
    const th = document.createElement("th"); th.textContent = n; tr.appendChild(th);
    for (const k of ["swsc", "dtlc", "acc"]) {
      const td = cell(result.improvement_over_passive[n][k], n, `improvement.${k}`, 2);
      td.className = result.improvement_over_passive[n][k] > 0 ? "ok" : "";
      tr.appendChild(td);
    }
  }
  const poles = $("poles");
  poles.replaceChildren();
  const pt = document.createElement("table");
  pt.className = "numbers";
  headerRow(pt, ["controller", "pole<br><span class=unit>1/s</span>", "f<sub>n</sub><br><span class=unit>Hz</span>", "ζ<br><span class=unit>–</span>"]);
  const pb = pt.createTBody();
  for (const n of names) {
    const list = result.results[n].closed_loop_poles.filter(([, im]) => im >= 0);
    list.forEach(([re, im], j) => {
      const tr = pb.insertRow();
      const th = document.createElement("th"); th.textContent = j === 0 ? n : ""; tr.appendChild(th);
      const wn = Math.hypot(re, im);
      const td = document.createElement("td"); td.textContent = im === 0 ? fmt(re) : `${fmt(re)} ± ${fmt(im)}j`; tr.appendChild(td);
      tr.appendChild(Object.assign(document.createElement("td"), { textContent: fmt(wn / (2 * Math.PI)) }));
      tr.appendChild(Object.assign(document.createElement("td"), { textContent: wn > 0 ? fmt(-re / wn) : "—" }));
    });
  }
  poles.appendChild(pt);
  $("download-csv").disabled = false;
  $("download-json").disabled = false;
}

function download(name, type, text) {
  const url = URL.createObjectURL(new Blob([text], { type }));
  const a = Object.assign(document.createElement("a"), { href: url, download: name });
  document.body.appendChild(a); a.click(); a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 1000);
}

// Long format: one row per controller and time step, the CLI's columns after `controller`.
function toCsv(result) {
  const outputs = state.config.outputs;
  const lines = [["controller", "time"].concat(outputs).join(",")];
  for (const [n, r] of Object.entries(result.results)) {
    if (!r.series) continue;
    r.time.forEach((t, i) => { lines.push([n, t].concat(outputs.map((k) => r.series[k][i] ?? "")).join(",")); });
  }
  return lines.join("\n") + "\n";
}

async function start() {
  const r = await api("GET", "/api/config");
  state.config = r.data;
  buildForm(state.config);
  $("setup").addEventListener("submit", run);
  $("cancel").addEventListener("click", cancel);
  document.addEventListener("keydown", (e) => { if (e.key === "Escape") cancel(); });
  $("download-csv").addEventListener("click", () => download("suspensim-results.csv", "text/csv", toCsv(state.result)));
  $("download-json").addEventListener("click", () => download("suspensim-results.json", "application/json",
    JSON.stringify({ request: state.request, ...state.result }, null, 1)));
  document.body.dataset.ready = "true";
}

document.addEventListener("DOMContentLoaded", start);
