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
  "actuator-fields": [["force_limit", "force limit", "N", undefined, "optional"],
                      ["actuator_bandwidth", "bandwidth", "Hz", undefined, "optional"],
                      ["rate_limit", "rate limit", "N/s", undefined, "optional"]],
  // the semi-active damper's settings (the request's damper object)
  "damper-fields": [["c_min", "softest c_min", "N·s/m", undefined, "semi-only"],
                    ["c_max", "hardest c_max", "N·s/m", undefined, "semi-only"],
                    ["bandwidth_hz", "command bandwidth", "Hz", undefined, "semi-only"]],
  "road-fields": [
    ["speed_kmh", "speed V", "km/h"], ["bump_height", "bump height A_b", "m", undefined, "bump-only"],
    ["bump_length", "bump length L", "m", undefined, "bump-only"],
  ],
  "run-fields": [
    ["duration", "duration", "s"], ["warmup", "warm-up", "s"], ["dt", "time step dt", "s"],
    ["samples", "samples (cars)", "–"], ["seed", "seed", "–"],
  ],
};
const FREQUENCY_OUTPUTS = [
  { key: "swsc", title: "Suspension work stroke coefficient per road height", axis: "|SWSc / z_r| (1/m)" },
  { key: "dtlc", title: "Dynamic tyre load coefficient per road height", axis: "|DTLc / z_r| (1/m)" },
  { key: "acc", title: "Sprung-mass acceleration per road height", axis: "|a / z_r| (1/s²)" },
];

const state = { config: null, job: null, timer: null, result: null, request: null, durationEdited: false, profile: null };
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
  if (cls === "optional") input.dataset.optional = "true";
  if (index !== undefined) input.dataset.index = index;
  if (controller) input.dataset.controller = controller;
  input.value = value === undefined || value === null ? "" : String(value);
  input.setAttribute("aria-describedby", `err-${id}`);
  const u = document.createElement("span");
  u.className = "unit"; u.textContent = unit;
  const err = document.createElement("div");
  err.className = "error"; err.id = `err-${id}`; err.setAttribute("role", "alert");
  for (const node of [lab, input, u, err]) { if (cls && cls !== "optional") node.classList.add(cls); grid.appendChild(node); }
  input.addEventListener("input", () => { showError(input, ""); if (name === "duration") state.durationEdited = true; });
  return input;
}

function controllerColor(name, i) { return COLORS[name] || PALETTE[i % PALETTE.length]; }

function buildForm(cfg) {
  const d = cfg.defaults;
  for (const [gridId, list] of Object.entries(FIELDS)) {
    const grid = $(gridId);
    for (const [name, label, unit, index, cls] of list) {
      // a range without a default (null) follows the car: its field starts empty
      let value = index === undefined ? d[name] : (d[name] || [])[index];
      if (name === "duration") value = d.duration.bump;
      if (gridId === "damper-fields") value = d.damper[name];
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
  const words = { continuous: "over all time (continuous)", samples: "at the samples",
                  left: "left track", right: "right track", both: "both tracks" };
  for (const [id, choices, chosen] of [["f-bump_side", cfg.bump_sides, d.bump_side], ["f-instant", cfg.instants, d.instant]]) {
    for (const c of choices) $(id).appendChild(Object.assign(document.createElement("option"), { value: c, textContent: words[c] || c }));
    $(id).value = chosen;
  }
  const list = $("controller-list"), params = $("controller-params");
  // one box per family, its fields built from the family's parameter description (the
  // same one the CLI and the API check against)
  cfg.controllers.forEach((name, i) => {
    const lab = document.createElement("label");
    lab.className = "check controller";
    lab.innerHTML = `<input type="checkbox" id="c-${name}" value="${name}"> <span class="swatch" style="background:${controllerColor(name, i)}"></span>${name}`;
    list.appendChild(lab);
    const tick = lab.querySelector("input");
    tick.checked = PAPER_SET.includes(name);
    const described = cfg.parameters[name] || [];
    if (!described.length) return;
    const box = document.createElement("div");
    box.className = "param-box"; box.id = `params-${name}`;
    const dim = () => box.classList.toggle("unused", !tick.checked);
    tick.addEventListener("change", dim);
    dim();
    for (const p of described) {
      const head = document.createElement("div");
      head.className = "param-title"; head.textContent = `${name}: ${p.name}`;
      head.title = p.help;
      const help = document.createElement("div");
      help.className = "hint"; help.textContent = p.help;
      box.append(head, help);
      const grid = document.createElement("div");
      grid.className = "grid";
      p.labels.forEach((label, j) => {
        const input = addField(grid, p.name, label, p.units[j] === "1" ? "–" : p.units[j], j, null, name, p.default[j]);
        input.dataset.minimum = p.minimum; input.dataset.maximum = p.maximum;
      });
      box.appendChild(grid);
    }
    const buttons = document.createElement("div");
    buttons.className = "actions";
    if (name === "fslqr") buttons.appendChild(button("optimise-fslqr", "Optimise FSLQR weights", optimiseFslqr));
    if (name === "lqr") buttons.appendChild(button("design-lqr", "Show LQR gain", designLqr));
    if (buttons.children.length) box.appendChild(buttons);
    params.appendChild(box);
  });
  document.querySelectorAll("#range-fields input").forEach((n) => { n.placeholder = "Table 1 spread"; });
  $("f-road").addEventListener("change", updateRoad);
  $("f-profile").addEventListener("change", uploadProfile);
  $("f-repeat").addEventListener("change", updateRoad);
  $(fieldId("speed_kmh")).addEventListener("change", updateRoad);
  $("f-uncertainty").addEventListener("change", updateToggles);
  $("f-noise").addEventListener("change", updateToggles);
  $("f-damper").addEventListener("change", showDamperFields);
  buildVehicleModels(cfg);
  showDamperFields();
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
  const road = $("f-road").value, bump = road === "bump";
  document.querySelectorAll(".bump-only").forEach((n) => { n.hidden = !bump; });
  document.querySelectorAll(".random-only").forEach((n) => { n.hidden = road !== "random"; });
  document.querySelectorAll(".profile-only").forEach((n) => { n.hidden = road !== "profile"; });
  // a quarter car's wheel and a half car's track meet a bump on any side
  $("bump-side-row").hidden = !(bump && currentModel() === "full");
  if (state.durationEdited) return;
  if (road !== "profile") { $("f-duration").value = state.config.defaults.duration[road]; return; }
  // the API's default: the whole profile at the speed (in whole steps), or 10 s repeated
  const speed = Number($(fieldId("speed_kmh")).value) / 3.6, dt = Number($(fieldId("dt")).value);
  if (state.profile && speed > 0 && dt > 0) {
    $("f-duration").value = $("f-repeat").checked ? "10"
      : String(Number((dt * Math.floor(state.profile.length / speed / dt)).toPrecision(9)));
  }
}

// Send the chosen file to POST /api/profiles; keep its id and show its length and points.
async function uploadProfile() {
  const input = $("f-profile"), file = input.files[0];
  showError(input, "");
  state.profile = null;
  $("f-track").replaceChildren();
  if (!file) return;
  const limit = state.config.limits.max_profile_bytes;
  if (file.size > limit) {
    showError(input, `the file has ${file.size.toLocaleString("en")} bytes, more than the limit of ${limit.toLocaleString("en")}`);
    return;
  }
  $("profile-info").textContent = `Reading ${file.name}…`;
  const crg = file.name.toLowerCase().endsWith(".crg");
  const res = await fetch(`/api/profiles?name=${encodeURIComponent(file.name)}`, {
    method: "POST", headers: { "Content-Type": crg ? "application/octet-stream" : "text/csv" },
    body: await file.arrayBuffer() });
  const data = await res.json().catch(() => ({ detail: res.statusText }));
  if (!res.ok) {
    const d = data.detail;
    showError(input, Array.isArray(d) ? d.map((e) => e.msg).join("; ") : String(d));
    $("profile-info").textContent = "No profile uploaded.";
    return;
  }
  state.profile = data;
  for (const t of data.tracks) {
    const opt = document.createElement("option");
    opt.value = t; opt.textContent = t;
    $("f-track").appendChild(opt);
  }
  $("profile-info").textContent = `${data.name}: ${data.points.toLocaleString("en")} points over ` +
    `${Number(data.length.toPrecision(6))} m (mean spacing ${Number(data.spacing.toPrecision(3))} m), ` +
    `track${data.tracks.length > 1 ? "s" : ""} ${data.tracks.join(", ")}` +
    (data.trimmed ? `; ${data.trimmed} NaN border point(s) trimmed` : "");
  updateRoad();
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
  const lim = input.dataset.minimum !== undefined
    ? { minimum: Number(input.dataset.minimum), maximum: Number(input.dataset.maximum) }
    : state.config.fields[input.dataset.field] || {};
  const v = Number(text);
  let msg = "";
  if (text === "" && input.dataset.optional) { showError(input, ""); return undefined; }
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
    // left empty, a range follows the car: Table 1's relative spread about its mass
    if (!$("f-uncertainty").checked || inputs.every((n) => n.value.trim() === "")) continue;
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
  if (req.road === "profile") {
    if (!state.profile) { showError($("f-profile"), "choose a profile file"); ok = false; }
    else Object.assign(req, { profile: state.profile.id, track: $("f-track").value, repeat: $("f-repeat").checked });
  }
  if (req.road === "bump") req.bump_side = $("f-bump_side").value;
  const roadFields = ["speed_kmh"].concat(req.road === "bump" ? ["bump_height", "bump_length"] : []);
  for (const name of roadFields.concat(["duration", "warmup", "dt", "samples", "seed"])) {
    const v = value(name);
    if (v === null) ok = false; else req[name] = v[0];
  }
  const actuator = actuatorRequest();
  if (actuator === null) ok = false; else Object.assign(req, actuator);
  const damper = damperRequest();
  if (damper === null) ok = false; else req.damper = damper;
  req.bump_stops = $("f-bump-stops").checked;
  req.lift_off = $("f-lift-off").checked;
  req.comfort = $("f-comfort").checked;
  req.controllers = controllerSpecs();
  if (req.controllers === null) ok = false;
  else if (!req.controllers.length) { $("err-form").textContent = "Tick at least one controller."; ok = false; }
  if (ok && req.samples && req.duration && req.dt && req.controllers) {
    const runs = req.controllers.length + (req.controllers.some((c) => c.controller === "passive") ? 0 : 1);
    const work = runs * (req.samples + (req.samples > 1 ? 1 : 0)) * Math.round((req.duration + req.warmup) / req.dt);
    if (work > state.config.limits.max_work) {
      showError($(fieldId("samples")), `too much work: ${work.toLocaleString("en")} car-steps > ${state.config.limits.max_work.toLocaleString("en")}`);
      ok = false;
    }
  }
  return ok ? req : null;
}

// The ticked controllers with the settings of their fields, or null if one is invalid.
function controllerSpecs() {
  let ok = true;
  const specs = [];
  for (const name of state.config.controllers) {
    if (!$(`c-${name}`).checked) continue;
    const spec = { controller: name };
    for (const p of state.config.parameters[name] || []) {
      const v = readInputs(p.labels.map((_, j) => $(fieldId(p.name, j, name))));
      // untouched defaults are left to the server, which designs them for the given car
      if (v === null) ok = false; else if (v.some((x, j) => x !== p.default[j])) spec[p.name] = v;
    }
    specs.push(spec);
  }
  return ok ? specs : null;
}

// The actuator's fields; a blank one is the ideal actuator's (none).
function actuatorRequest() {
  const out = {};
  for (const [name] of FIELDS["actuator-fields"]) {
    const v = checkNumber($(fieldId(name)));
    if (v === null) return null;
    out[name] = v === undefined ? null : v;
  }
  return out;
}

function damperRequest() {
  const kind = $("f-damper").value;
  if (kind === "passive") return { kind };
  const out = { kind };
  for (const [name] of FIELDS["damper-fields"]) {
    const v = checkNumber($(fieldId(name)));
    if (v === null || v === undefined) { if (v === undefined) showError($(fieldId(name)), "give a number"); return null; }
    out[name] = v;
  }
  return out;
}

function showDamperFields() {
  const semi = $("f-damper").value === "semi-active";
  document.querySelectorAll(".semi-only").forEach((n) => { n.hidden = !semi; });
}

// ---- the whole car ---------------------------------------------------------------

// The half and the full car's fields, from /api/config's description of each model: the
// body's in a grid, the per-corner ones in a table with a column per corner, prefilled
// with the example cars.
function buildVehicleModels(cfg) {
  for (const t of cfg.tracks || []) {
    $("f-tracks").appendChild(Object.assign(document.createElement("option"), { value: t, textContent: t }));
  }
  $("f-model").addEventListener("change", () => buildWholeCar(cfg));
  $("f-freq-signal").addEventListener("change", drawBodyFrequency);
  buildWholeCar(cfg);
}

function currentModel() { return $("f-model").value; }

// A list above each time plot of a whole car: the metric's signals (every corner's, the
// body's heave, pitch and roll), from /api/config; the first is shown at the start.
function buildSeriesChoices(cfg, model) {
  const grid = $("series-signals");
  grid.replaceChildren();
  if (model === "quarter") return;
  for (const m of METRICS) {
    const id = `f-series-${m.key}`;
    const lab = Object.assign(document.createElement("label"), { htmlFor: id, textContent: `${m.label} plot` });
    const select = Object.assign(document.createElement("select"), { id });
    for (const s of cfg.models[model].series[m.key]) {
      select.appendChild(Object.assign(document.createElement("option"), { value: s.name, textContent: s.name, title: s.description }));
    }
    select.addEventListener("change", () => drawSeries(state.result));
    const unit = Object.assign(document.createElement("span"), { className: "unit" });
    const err = Object.assign(document.createElement("div"), { className: "error", id: `err-${id}` });
    grid.append(lab, select, unit, err);
  }
}

function buildWholeCar(cfg) {
  const model = currentModel(), whole = model !== "quarter";
  document.querySelectorAll(".quarter-only").forEach((n) => { n.hidden = whole; });
  document.querySelectorAll(".body-only").forEach((n) => { n.hidden = !whole; });
  document.querySelectorAll(".full-only").forEach((n) => { n.hidden = model !== "full"; });
  // results of another car would be read as this one's
  for (const id of ["body-box", "body-frequency-box", "exact-box", "frequency-box", "quarter-tables"]) $(id).hidden = true;
  for (const m of METRICS) $(`chart-${m.key}`).replaceChildren();
  state.result = null;
  $("download-csv").disabled = true; $("download-json").disabled = true;
  buildSeriesChoices(cfg, model);
  $("vehicle-hint").textContent = whole ? `(the example ${model} car: examples/vehicles/${model}.toml)` : "(paper Table 1, nominal)";
  // the controllers that do not run on a whole car yet are greyed out, not sent
  for (const name of cfg.controllers) {
    const tick = $(`c-${name}`), off = whole && !cfg.body_controllers.includes(name);
    tick.disabled = off;
    tick.parentElement.title = off ? `${name} does not run on a ${model} car yet` : "";
  }
  $("body-hint").replaceChildren(...(whole ? bodyHint(cfg) : []));
  // the roads that a whole car does not run on yet are greyed out
  for (const opt of $("f-road").options) opt.disabled = whole && !cfg.body_roads.includes(opt.value);
  if (whole && !cfg.body_roads.includes($("f-road").value)) $("f-road").value = "random";
  updateRoad();
  const grid = $("body-fields"), table = $("corner-table");
  grid.replaceChildren(); table.replaceChildren();
  if (!whole) return;
  const desc = cfg.models[model];
  for (const f of desc.body) {
    // a list (the full car's track, front and rear) is a field per axle
    if (Array.isArray(f.default)) {
      f.default.forEach((v, j) => { addField(grid, f.name, `${f.name} ${f.labels[j]}`, f.unit, j, null, "vehicle", v).title = f.description; });
    } else addField(grid, f.name, f.name, f.unit, undefined, null, "vehicle", f.default).title = f.description;
  }
  headerRow(table, [""].concat(desc.corners.map((c) => c.toUpperCase()), [""]));
  const body = table.createTBody();
  for (const f of desc.corner_fields) {
    const tr = body.insertRow();
    tr.appendChild(Object.assign(document.createElement("th"), { textContent: f.name, title: f.description }));
    desc.corners.forEach((c, j) => {
      const td = tr.insertCell();
      const id = fieldId(f.name, j, "vehicle");
      const input = Object.assign(document.createElement("input"), { id, type: "text", inputMode: "decimal", spellcheck: false });
      input.value = String(f.default[j]);
      input.dataset.field = f.name; input.dataset.index = j;
      input.setAttribute("aria-label", `${f.name} ${c.toUpperCase()} (${f.unit})`);
      input.setAttribute("aria-describedby", `err-${id}`);
      input.addEventListener("input", () => showError(input, ""));
      const err = Object.assign(document.createElement("div"), { className: "error", id: `err-${id}` });
      err.setAttribute("role", "alert");
      td.append(input, err);
    });
    tr.appendChild(Object.assign(document.createElement("td"), { className: "unit", textContent: f.unit }));
  }
}

// What a whole car runs, from /api/config (the server's lists, so that it cannot go stale).
function bodyHint(cfg) {
  const code = (t) => Object.assign(document.createElement("code"), { textContent: t });
  const list = (items) => items.flatMap((t, i) => (i ? [", ", code(t)] : [code(t)]));
  return ["A whole car runs ", ...list(cfg.body_controllers), " (each designed on the whole car, its weights at every corner) on the road ",
    ...list(cfg.body_roads), ", with sensor noise and an ideal or lagged actuator; not yet: ", ...list(cfg.body_not_yet),
    ". Results are keyed by signal name (", code("acc"), " at the CG, ", code("pitch_acc"), ", ", code("roll_acc"), ", ", code("swsc_fl"), ", …); ",
    "the exact statistics are of the random road."];
}

// The request's "vehicle" and "tracks" of the whole car on the page, or null if a field is invalid.
function wholeCarRequest() {
  const model = currentModel(), desc = state.config.models[model];
  const vehicle = { model };
  let ok = true;
  for (const f of desc.body) {
    const list = Array.isArray(f.default);
    const v = readInputs(list ? f.default.map((_, j) => $(fieldId(f.name, j, "vehicle"))) : [$(fieldId(f.name, undefined, "vehicle"))]);
    if (v === null) ok = false; else vehicle[f.name] = list ? v : v[0];
  }
  for (const f of desc.corner_fields) {
    const v = readInputs(desc.corners.map((_, j) => $(fieldId(f.name, j, "vehicle"))));
    if (v === null) ok = false; else vehicle[f.name] = v;
  }
  return ok ? { vehicle, tracks: model === "full" ? $("f-tracks").value : "independent" } : null;
}

// A request of the form for a whole car: its vehicle in place of the quarter car's fields,
// without what the whole car does not run yet.
function asWholeCar(req) {
  const car = wholeCarRequest();
  if (car === null) return null;
  const out = { ...req, ...car, instant: $("f-instant").value };
  for (const k of FIELDS["vehicle-fields"].map(([n]) => n).concat(["ms_range", "mu_range", "force_limit",
    "actuator_bandwidth", "rate_limit", "damper", "bump_stops", "lift_off", "comfort", "profile", "track", "repeat"])) delete out[k];
  if (out.controllers) out.controllers = out.controllers.filter((c) => state.config.body_controllers.includes(c.controller));
  return out;
}

// One table, a row per signal: each controller's RMS (the API's, keyed by signal name),
// its improvement over passive where there is one, and its peak where a run gave one.
function renderBodyTable(rows, where) {
  const names = Object.keys(rows);
  const signals = state.config.models[currentModel()].outputs.filter((k) => names.some((n) => k in rows[n].rms));
  const peaks = names.some((n) => rows[n].peak);
  const t = $("body-table");
  t.replaceChildren();
  headerRow(t, ["signal"].concat(...names.map((n) => [`${n} RMS`, `${n} vs passive<br><span class=unit>%</span>`]
    .concat(peaks ? [`${n} peak`] : []))));
  const body = t.createTBody();
  for (const k of signals) {
    const tr = body.insertRow();
    tr.appendChild(Object.assign(document.createElement("th"), { textContent: k }));
    for (const n of names) {
      tr.appendChild(cell(rows[n].rms[k], n, `body.rms.${k}`));
      const better = (rows[n].improvement || {})[k];
      tr.appendChild(cell(better === undefined ? null : better, n, `body.improvement.${k}`, 2));
      if (peaks) tr.appendChild(cell(rows[n].peak ? rows[n].peak[k] : null, n, `body.peak.${k}`));
    }
  }
  $("body-where").textContent = where;
  $("body-box").hidden = false;
}

// A row per controller of a whole-car run: its limits, divergence and ISO 2631-1 comfort.
function renderBodyRuns(result) {
  const t = $("body-runs-table");
  t.replaceChildren();
  headerRow(t, ["controller", "limits<br><span class=unit>SWSc, DTLc &lt; 1</span>", "diverged<br><span class=unit>cars</span>",
    "a<sub>w</sub><br><span class=unit>m/s²</span>", "VDV<br><span class=unit>m/s<sup>1.75</sup></span>",
    "crest factor<br><span class=unit>–</span>", "comfort (Annex C)<br><span class=unit></span>"]);
  const body = t.createTBody();
  for (const [n, r] of Object.entries(result.results)) {
    const tr = body.insertRow();
    tr.appendChild(Object.assign(document.createElement("th"), { textContent: n }));
    const lim = Object.assign(document.createElement("td"), { textContent: r.within_limits ? "yes" : "NO", className: r.within_limits ? "ok" : "bad" });
    lim.dataset.controller = n; lim.dataset.key = "within_limits";
    tr.appendChild(lim);
    tr.appendChild(cell(r.diverged, n, "diverged"));
    const c = r.comfort;
    if (!c) {
      tr.appendChild(Object.assign(document.createElement("td"), { textContent: "needs dt ≤ 2.5 ms", colSpan: 4 }));
      continue;
    }
    tr.appendChild(cell(c.aw, n, "comfort.aw"));
    tr.appendChild(cell(c.vdv, n, "comfort.vdv"));
    tr.appendChild(cell(c.crest_factor, n, "comfort.crest_factor"));
    tr.appendChild(Object.assign(document.createElement("td"), { textContent: c.category.join(", ") || "—", className: "text" }));
  }
  $("body-runs-box").hidden = false;
}

async function bodyExactStatistics(req) {
  const common = {};
  for (const k of ["vehicle", "tracks", "road_class", "speed_kmh", "dt"]) common[k] = req[k];
  const rows = {};
  for (const [i, spec] of req.controllers.entries()) {
    const r = await api("POST", "/api/analyze", { ...common, ...spec });
    if (!r.ok) { showApiErrors(asControllerLoc(r.data.detail, i), req); return; }
    rows[spec.controller] = { rms: r.data.rms, improvement: r.data.improvement_over_passive };
  }
  state.exact = rows;
  $("body-runs-box").hidden = true;
  renderBodyTable(rows, `(exact stationary RMS of the ${req.vehicle.model} car, ISO 8608 class ${req.road_class} ` +
    `at ${req.speed_kmh} km/h, ${req.tracks} tracks, dt = ${req.dt} s)`);
}

function renderBodyCompare(result, req) {
  const rows = {};
  for (const [n, r] of Object.entries(result.results)) {
    rows[n] = { rms: r.rms, peak: r.peak, improvement: result.improvement_over_passive[n] };
  }
  state.result = result;
  const first = Object.values(result.results)[0];
  const road = first.road === "bump"
    ? `a bump A_b = ${first.bump_height} m, L = ${first.bump_length} m under ${first.bump_side === "both" ? "both tracks" : `the ${first.bump_side} track`}`
    : `ISO 8608 class ${first.road_class}`;
  const instant = first.rms_instant === "samples" ? "RMS at the samples" : "RMS over all time";
  $("summary").textContent = `${Object.keys(rows).join(", ")} on ${req.samples} sampled ${req.vehicle.model} car(s), ` +
    `${road} at ${first.speed_kmh} km/h, ${first.duration} s at dt = ${first.dt} s: mean ${instant} by signal.`;
  renderBodyTable(rows, `(mean over ${req.samples} car(s) of the ${instant}, peaks at the samples; ${road} at ` +
    `${first.speed_kmh} km/h, ${first.tracks} tracks)`);
  renderBodyRuns(result);
  $("summary").textContent += " Plots: first sampled car, the signals chosen above them.";
  drawSeries(result);
  $("download-json").disabled = false;
  $("download-csv").disabled = !Object.values(result.results).some((r) => r.series);
}

async function bodyFrequencyResponse(req) {
  const body = { controllers: req.controllers, vehicle: req.vehicle, tracks: req.tracks === "coherent" ? "independent" : req.tracks,
                 speed_kmh: req.speed_kmh };
  const r = await api("POST", "/api/frequency", body);
  if (!r.ok) { showApiErrors(r.data.detail, req); return; }
  state.frequency = r.data;
  const select = $("f-freq-signal"), keep = select.value;
  select.replaceChildren();
  const first = Object.values(r.data.magnitude)[0] || {};
  for (const k of Object.keys(first)) select.appendChild(Object.assign(document.createElement("option"), { value: k, textContent: k }));
  select.value = keep in first ? keep : "acc";
  $("body-frequency-where").textContent = `(the ${r.data.model} car at ${r.data.speed_kmh} km/h, per m of road height under ` +
    "the front wheel of the left track, the rear wheel meeting it (a+b)/V later)";
  $("body-frequency-box").hidden = false;
  drawBodyFrequency();
}

function drawBodyFrequency() {
  const data = state.frequency, k = $("f-freq-signal").value;
  if (!data || !data.model || !k) return;
  const names = Object.keys(data.magnitude);
  SuspPlot.lineChart($("freq-body"), {
    width: chartWidth($("freq-body")), title: `|${k}| per m of road height`, xLabel: "frequency (Hz)", yLabel: `|${k} / z_r|`,
    logX: true, logY: true,
    series: names.map((n, i) => ({ name: n, color: controllerColor(n, i), x: data.frequency_hz, y: data.magnitude[n][k] })),
  });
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
    } else if (loc[0] === "vehicle") {
      input = (loc[1] && ($(fieldId(loc[1], undefined, "vehicle")) || $(fieldId(loc[1], 0, "vehicle")))) || $("f-model");
    } else if (loc[0] === "tracks") {
      input = $("f-tracks");
    } else if (loc[0] === "damper" && typeof loc[1] === "string") {
      input = $(fieldId(loc[1]));
    } else if (loc[0] === "damper" || loc[0] === "bump_stops") {
      input = $(loc[0] === "damper" ? "f-damper" : "f-bump-stops");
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
  const req = currentModel() === "quarter" ? buildRequest() : asWholeCar(buildRequest() || {});
  if (!req || !req.controllers) { if (!$("err-form").textContent) $("err-form").textContent = "Fix the marked fields."; return; }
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
  if (r.data.status === "done") {
    finish();
    if (state.request.vehicle) renderBodyCompare(r.data.result, state.request);
    else render(r.data.result, state.request);
  }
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

// ---- exact statistics and frequency response ---------------------------------------

// Loc of a one-controller request (analyze) as the loc of that controller in the form.
function asControllerLoc(detail, index) {
  const own = new Set(["controller", "weights", "gains"]);
  return (Array.isArray(detail) ? detail : [{ loc: [], msg: String(detail) }]).map((d) => (
    d.loc && own.has(d.loc[1]) ? { ...d, loc: ["body", "controllers", index, ...d.loc.slice(1)] } : d));
}

async function exactStatistics() {
  const req = buildRequest();
  if (!req) { if (!$("err-form").textContent) $("err-form").textContent = "Fix the marked fields."; return; }
  $("err-form").textContent = "";
  if (currentModel() !== "quarter") {
    const whole = asWholeCar(req);
    if (!whole) { $("err-form").textContent = "Fix the marked fields."; return; }
    $("exact").disabled = true;
    await bodyExactStatistics(whole);
    $("exact").disabled = false;
    return;
  }
  const common = {};
  for (const k of ["ms", "mu", "ks", "cs", "kt", "ct", "z_max", "ms_range", "mu_range", "travel_noise",
                   "acc_noise", "no_noise", "road_class", "speed_kmh", "dt", "actuator_bandwidth"]) common[k] = req[k];
  $("exact").disabled = true;
  const rows = [];
  for (const [i, spec] of req.controllers.entries()) {
    const r = await api("POST", "/api/analyze", { ...common, ...spec });
    if (!r.ok) { $("exact").disabled = false; showApiErrors(asControllerLoc(r.data.detail, i), req); return; }
    rows.push(r.data);
  }
  $("exact").disabled = false;
  state.exact = rows;
  $("exact-where").textContent = `(Lyapunov equation: ISO 8608 class ${req.road_class} at ${req.speed_kmh} km/h, ` +
    `dt = ${req.dt} s, sensor noise ${req.no_noise ? "off" : "on"}${req.actuator_bandwidth ? `, actuator ${req.actuator_bandwidth} Hz` : ""}; no sampling error)`;
  const t = $("exact-table");
  t.replaceChildren();
  headerRow(t, ["controller"].concat(METRICS.map((m) => `${m.label} RMS<br><span class="unit">${m.unit}</span>`),
    ["SWSc vs passive<br><span class=unit>%</span>", "DTLc vs passive<br><span class=unit>%</span>", "acc. vs passive<br><span class=unit>%</span>"]));
  const body = t.createTBody();
  for (const out of rows) {
    const tr = body.insertRow();
    tr.appendChild(Object.assign(document.createElement("th"), { textContent: out.controller }));
    for (const m of METRICS) tr.appendChild(cell(out.rms[m.key], out.controller, `exact.rms.${m.key}`));
    for (const k of ["swsc", "dtlc", "acc"]) tr.appendChild(cell(out.improvement_over_passive[k], out.controller, `exact.improvement.${k}`, 2));
  }
  $("exact-box").hidden = false;
}

async function frequencyResponse() {
  const req = buildRequest();
  if (!req) { if (!$("err-form").textContent) $("err-form").textContent = "Fix the marked fields."; return; }
  $("err-form").textContent = "";
  if (currentModel() !== "quarter") {
    const whole = asWholeCar(req);
    if (!whole) { $("err-form").textContent = "Fix the marked fields."; return; }
    $("frequency").disabled = true;
    await bodyFrequencyResponse(whole);
    $("frequency").disabled = false;
    return;
  }
  const body = { controllers: req.controllers, dt: req.dt };
  for (const k of ["ms", "mu", "ks", "cs", "kt", "ct", "z_max"]) body[k] = req[k];
  $("frequency").disabled = true;
  const r = await api("POST", "/api/frequency", body);
  $("frequency").disabled = false;
  if (!r.ok) { showApiErrors(r.data.detail, req); return; }
  state.frequency = r.data;
  const inv = r.data.invariant_frequencies_hz;
  $("frequency-where").textContent = `(closed loop at dt = ${req.dt} s, nominal car; invariant points of the passive car: ` +
    `body acceleration at ${fmt(inv.acc)} Hz = √(k_t/m_u)/2π, SWSc at ${fmt(inv.swsc)} Hz)`;
  const names = Object.keys(r.data.magnitude);
  FREQUENCY_OUTPUTS.forEach((o) => {
    SuspPlot.lineChart($(`freq-${o.key}`), {
      width: chartWidth($(`freq-${o.key}`)), title: o.title, xLabel: "frequency (Hz)", yLabel: o.axis, logX: true, logY: true,
      series: names.map((n, i) => ({ name: n, color: controllerColor(n, state.config.controllers.indexOf(n) >= 0 ? state.config.controllers.indexOf(n) : i),
                                     x: r.data.frequency_hz, y: r.data.magnitude[n][o.key] })),
    });
  });
  $("frequency-box").hidden = false;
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

// Draw at the box's own width (within reason), so that a phone gets legible text rather
// than a desktop chart scaled down.
function chartWidth(box) { return Math.min(560, Math.max(340, box.clientWidth || 560)); }

// How far each Monte Carlo RMS is from the exact one (random road, linear stable loop).
function renderMonteCarloExact(result, names) {
  const have = names.filter((n) => result.results[n].exact_rms);
  $("mc-exact-box").hidden = !have.length;
  const t = $("mc-exact-table");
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
    : req.road === "profile" ? `profile ${state.profile ? state.profile.name : req.profile}, track ${req.track}${req.repeat ? ", repeated" : ""}`
    : `ISO 8608 class ${req.road_class}`;
  const act = [req.force_limit ? `force limit ${req.force_limit} N` : "", req.actuator_bandwidth ? `bandwidth ${req.actuator_bandwidth} Hz` : "",
    req.rate_limit ? `rate limit ${req.rate_limit} N/s` : "",
    req.damper && req.damper.kind === "semi-active" ? `semi-active damper ${req.damper.c_min}–${req.damper.c_max} N·s/m` : "",
    req.bump_stops ? "bump stops" : "", req.lift_off ? "" : "linear tyre (no lift-off)"].filter(Boolean);
  $("summary").textContent = `${where} at ${req.speed_kmh} km/h · ${first.duration} s at dt = ${first.dt} s · ` +
    `${req.samples} car(s), seed ${req.seed}${req.no_uncertainty ? ", nominal masses" : ""}${req.road === "random" ? ` · cars start ${first.start === "stationary" ? "stationary" : "at rest"}` : ""} · sensor noise ${req.no_noise ? "off" : "on"} · plots: first sampled car` +
    (act.length ? ` · actuator: ${act.join(", ")}` : "") +
    (result.passive_baseline_added ? " · passive added as the baseline" : "");
  drawSeries(result);
  $("quarter-tables").hidden = false;
  const rms = $("rms-table");
  rms.replaceChildren();
  headerRow(rms, ["controller"].concat(METRICS.map((m) => `${m.label} RMS<br><span class="unit">${m.unit}</span>`),
    ["SWSc peak<br><span class=unit>–</span>", "DTLc peak<br><span class=unit>–</span>", "limits<br><span class=unit>SWSc, DTLc &lt; 1</span>", "diverged<br><span class=unit>cars</span>"],
    ["wheel off<br><span class=unit>% of samples</span>", "longest flight<br><span class=unit>s</span>",
     "stop hits<br><span class=unit>all cars</span>", "peak stop force<br><span class=unit>N</span>"]));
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
    // the limit events (simulate --json's): blank where the limit is not modelled
    const events = [[r.lift_off_fraction === null || r.lift_off_fraction === undefined ? null : 100 * r.lift_off_fraction, "lift_off_fraction"],
      [r.longest_flight, "longest_flight"], [r.bump_stop_hits, "bump_stop_hits"], [r.peak_stop_force, "peak_stop_force"]];
    for (const [v, key] of events) {
      if (v === null || v === undefined) tr.appendChild(Object.assign(document.createElement("td"), { textContent: "—" }));
      else tr.appendChild(cell(v, n, key));
    }
  }
  renderMonteCarloExact(result, names);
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
  const comfort = $("comfort-table");
  comfort.replaceChildren();
  headerRow(comfort, ["controller", "a<sub>w</sub><br><span class=unit>m/s²</span>", "VDV<br><span class=unit>m/s<sup>1.75</sup></span>",
    "crest factor<br><span class=unit>–</span>", "comfort (Annex C)<br><span class=unit></span>"]);
  const cb = comfort.createTBody();
  for (const n of names) {
    const c = result.results[n].comfort;
    const tr = cb.insertRow();
    tr.appendChild(Object.assign(document.createElement("th"), { textContent: n }));
    if (!c) {
      const td = Object.assign(document.createElement("td"), { textContent: req.comfort ? "needs dt ≤ 2.5 ms" : "not asked for", colSpan: 4 });
      tr.appendChild(td);
      continue;
    }
    tr.appendChild(cell(c.aw, n, "comfort.aw"));
    tr.appendChild(cell(c.vdv, n, "comfort.vdv"));
    tr.appendChild(cell(c.crest_factor, n, "comfort.crest_factor"));
    const cat = Object.assign(document.createElement("td"), { textContent: c.category.join(", ") || "—" });
    cat.className = "text"; tr.appendChild(cat);
  }
  const poles = $("poles");
  poles.replaceChildren();
  const pt = document.createElement("table");
  pt.className = "numbers";
  headerRow(pt, ["controller", "z", "|z|", "angle<br><span class=unit>°</span>", "f<br><span class=unit>Hz</span>", "ζ<br><span class=unit>–</span>", "mode"]);
  const pb = pt.createTBody();
  for (const n of names) {
    const list = result.results[n].discrete_poles.filter(p => p.z[1] >= 0);
    list.forEach((p, j) => {
      const tr = pb.insertRow();
      const th = document.createElement("th"); th.textContent = j === 0 ? n : ""; tr.appendChild(th);
      const [re, im] = p.z;
      const text = im === 0 ? fmt(re) : `${fmt(re)} ± ${fmt(im)}j`;
      const mode = { oscillatory: "", real: "", alternating: "sign flips every step (half the sampling frequency)", deadbeat: "gone after one step" }[p.kind];
      for (const v of [text, fmt(p.magnitude), fmt(p.angle_deg), fmt(p.frequency_hz), fmt(p.damping), mode]) {
        const td = document.createElement("td"); td.textContent = v; if (p.note) td.title = p.note; tr.appendChild(td);
      }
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

// The signal each of the four time plots shows: the quarter car's metric itself, or the
// one of a whole car's signals (swsc_fl, pitch_acc, ...) chosen above the plots.
function seriesSignal(m) {
  const select = $(`f-series-${m.key}`);
  return currentModel() === "quarter" || !select || !select.value ? m.key : select.value;
}

function unitText(unit) {
  return unit === "1" ? "–" : unit.replace("^2", "²");
}

// The four time plots of the first sampled car, one trace per controller, of the
// signals seriesSignal picks (the same drawing for every model).
function drawSeries(result) {
  if (!result) return;
  const names = Object.keys(result.results);
  const whole = currentModel() !== "quarter";
  METRICS.forEach((m) => {
    const k = seriesSignal(m), box = $(`chart-${m.key}`);
    const about = whole ? state.config.models[currentModel()].series[m.key].find((s) => s.name === k) : null;
    SuspPlot.lineChart(box, {
      width: chartWidth(box), title: about ? `${m.label}: ${k}` : m.title, xLabel: "time (s)",
      yLabel: about ? `${k} (${unitText(about.unit)})` : m.axis,
      series: names.filter((n) => result.results[n].series && k in result.results[n].series).map((n, i) => ({
        name: n, color: controllerColor(n, state.config.controllers.indexOf(n) >= 0 ? state.config.controllers.indexOf(n) : i),
        x: result.results[n].time, y: result.results[n].series[k] })),
    });
  });
}

// Long format: one row per controller and time step, the CLI's columns after `controller`
// (a whole car's: every series the server returned, by signal name, in its order).
function toCsv(result) {
  const first = Object.values(result.results).find((r) => r.series);
  const outputs = state.request && state.request.vehicle ? Object.keys(first ? first.series : {}) : state.config.outputs;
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
  $("exact").addEventListener("click", exactStatistics);
  $("frequency").addEventListener("click", frequencyResponse);
  document.addEventListener("keydown", (e) => { if (e.key === "Escape") cancel(); });
  $("download-csv").addEventListener("click", () => download("suspensim-results.csv", "text/csv", toCsv(state.result)));
  $("download-json").addEventListener("click", () => download("suspensim-results.json", "application/json",
    JSON.stringify({ request: state.request, ...state.result }, null, 1)));
  document.body.dataset.ready = "true";
}

document.addEventListener("DOMContentLoaded", start);
